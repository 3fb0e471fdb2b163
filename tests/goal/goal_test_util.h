// Helpers shared by the goal-stage tests: where the shared data and the
// project's fixtures are, the seven RLBench tasks' file names, and a
// synthetic table-top scene with known geometry.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "goal/camera.h"
#include "goal/point_cloud.h"
#include "goal/rigid_transform.h"

namespace i2a::goal::testing {

// "" when I2A_SHARED_DIR is unset or does not hold the RLBench fixtures.
inline std::string rlbench_dir() {
  const char* d = std::getenv("I2A_SHARED_DIR");
  if (d == nullptr) return "";
  const std::string p = std::string(d) + "/fixtures/rlbench-imagine2act";
  return std::filesystem::is_directory(p) ? p : "";
}

inline std::string source_dir() {
  const char* d = std::getenv("I2A_SOURCE_DIR");
#ifdef I2A_GOAL_TEST_SOURCE_DIR
  return d ? d : I2A_GOAL_TEST_SOURCE_DIR;
#else
  return d ? d : ".";
#endif
}

inline std::string build_dir() {
  const char* d = std::getenv("I2A_BUILD_DIR");
#ifdef I2A_GOAL_TEST_BUILD_DIR
  return d ? d : I2A_GOAL_TEST_BUILD_DIR;
#else
  return d ? d : ".";
#endif
}

struct RlbenchTask {
  const char* task;   // imagined/<task>, configs/<task>.yaml
  const char* rgb;    // image/rgb/<rgb>.png
  const char* depth;  // image/depth/<depth>.png
  double scale2;      // configs/<task>.yaml scale_2
};

inline const std::vector<RlbenchTask>& rlbench_tasks() {
  static const std::vector<RlbenchTask> k = {
      {"phone_on_base", "phone_on_base", "phone_on_base", 3.0},
      {"place_cups", "place_cups", "place_cups", 1.5},
      {"put_knife_in_knife_block", "put_knife_in_knife_block", "put_kinfe_in_knife_block", 3.0},
      {"put_plate_in_colored_dish_rack", "put_plate", "put_plate", 1.5},
      {"put_toilet_roll_on_stand", "put_roll", "put_roll", 1.5},
      {"stack_cups", "stack_cup", "stack_cup", 2.5},
      {"stack_wine", "stack_wine", "stack_wine", 1.7},
  };
  return k;
}

// The release's camera-to-world extrinsic of the front camera.
inline RigidTransform rlbench_extrinsic() {
  Eigen::Matrix4d m;
  m << 1.19209290e-07, -4.22617942e-01, -9.06307936e-01, 1.34999919e+00, -1.00000000e+00, -5.96046448e-07, 1.49011612e-07,
      3.71546562e-08, -5.66244125e-07, 9.06307936e-01, -4.22617912e-01, 1.57999933e+00, 0, 0, 0, 1;
  return RigidTransform::from_matrix(m);
}

// box_surface()'s face colours, indexed by axis * 2 + (positive side).
inline Rgb8 face_color(int axis, bool positive) {
  const Rgb8 colors[6] = {{200, 40, 30}, {40, 200, 30}, {30, 40, 200}, {200, 200, 30}, {200, 30, 200}, {30, 200, 200}};
  return colors[axis * 2 + (positive ? 1 : 0)];
}

// A box surface (closed, 6 faces) sampled on a grid of `step`, centred at
// the origin, with a colour per face (so that it is not symmetric in colour).
inline PointCloud box_surface(const Eigen::Vector3d& size, double step) {
  PointCloud c;
  const Eigen::Vector3d h = size / 2;
  for (int axis = 0; axis < 3; ++axis) {
    const int a = (axis + 1) % 3, b = (axis + 2) % 3;
    for (int side = 0; side < 2; ++side) {
      for (double u = -h[a]; u <= h[a] + 1e-12; u += step) {
        for (double v = -h[b]; v <= h[b] + 1e-12; v += step) {
          Eigen::Vector3d p;
          p[axis] = side ? h[axis] : -h[axis];
          p[a] = u;
          p[b] = v;
          c.push_back(p, face_color(axis, side == 1));
        }
      }
    }
  }
  return c;
}

}  // namespace i2a::goal::testing

namespace i2a::goal::testing {

// A synthetic RLBench-like table-top view, ray-cast analytically: a table
// plane (z = 0.75 in the world frame, with z up), boxes standing on it (yaw
// about world z), and nothing (the far plane) elsewhere. Camera: the
// release's front camera and extrinsic at `width` x `width`.
struct SceneBox {
  Eigen::Vector3d center;  // world
  Eigen::Vector3d size;
  double yaw = 0.0;
  Rgb8 color{200, 50, 50};
  int id = 0;              // written to the label image
  bool face_colors = false;  // per-face colours (box_surface's), breaking symmetry
};


struct SyntheticView {
  cv::Mat rgb_bgr;   // CV_8UC3
  cv::Mat depth;     // CV_64FC1 metres (far plane 4.5 where nothing is hit)
  cv::Mat label;     // CV_8UC1: 0 table/far, box ids elsewhere
  Intrinsics k;
};

// Ray-box intersection (slabs, in the box frame); `color` gets the hit
// face's colour for face-coloured boxes.
inline bool hit_box(const SceneBox& b, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double* t_hit, Rgb8* color) {
  const Eigen::Matrix3d r = axis_angle(Eigen::Vector3d::UnitZ(), b.yaw);
  const Eigen::Vector3d lo = r.transpose() * (o - b.center), ld = r.transpose() * d;
  double t0 = -1e30, t1 = 1e30;
  int face_axis = 0;
  bool face_positive = false;
  for (int a = 0; a < 3; ++a) {
    const double h = b.size[a] / 2;
    if (std::abs(ld[a]) < 1e-15) {
      if (lo[a] < -h || lo[a] > h) return false;
      continue;
    }
    double ta = (-h - lo[a]) / ld[a], tb = (h - lo[a]) / ld[a];
    // Entering through the -h face when moving in +direction.
    bool entry_positive = ld[a] < 0;
    if (ta > tb) std::swap(ta, tb);
    if (ta > t0) {
      t0 = ta;
      face_axis = a;
      face_positive = entry_positive;
    }
    t1 = std::min(t1, tb);
  }
  if (t0 > t1 || t1 <= 0) return false;
  *t_hit = t0 > 0 ? t0 : t1;
  *color = b.face_colors ? face_color(face_axis, face_positive) : b.color;
  return true;
}

inline SyntheticView render_view(const std::vector<SceneBox>& boxes, int width) {
  SyntheticView v;
  v.k = rlbench_front_intrinsics(width);
  v.rgb_bgr = cv::Mat(width, width, CV_8UC3);
  v.depth = cv::Mat(width, width, CV_64FC1);
  v.label = cv::Mat(width, width, CV_8UC1, cv::Scalar(0));
  const RigidTransform ext = rlbench_extrinsic();
  for (int y = 0; y < width; ++y) {
    for (int x = 0; x < width; ++x) {
      // Ray through the pixel: camera point at z = 1, then to world.
      const Eigen::Vector3d pc = v.k.backproject(x, y, 1.0);
      const Eigen::Vector3d o = ext.t, d = ext.R * pc;  // d has camera z = 1
      double best = 1e30;
      Rgb8 col{40, 60, 70};
      int id = 0;
      if (d.z() < 0) {
        const double t = (0.75 - o.z()) / d.z();
        const Eigen::Vector3d q = o + t * d;
        if (q.x() > -0.45 && q.x() < 0.9 && q.y() > -0.7 && q.y() < 0.7) {
          best = t;
          const int checker = (static_cast<int>(std::floor(q.x() * 20)) + static_cast<int>(std::floor(q.y() * 20))) & 1;
          col = checker ? Rgb8{180, 140, 80} : Rgb8{170, 130, 70};
        }
      }
      for (const SceneBox& b : boxes) {
        double t;
        Rgb8 c;
        if (hit_box(b, o, d, &t, &c) && t < best) {
          best = t;
          col = c;
          id = b.id;
        }
      }
      // d has unit camera z, so the ray parameter is the camera depth.
      const double z = best < 1e29 ? std::min(best, 4.5) : 4.5;
      v.depth.at<double>(y, x) = z;
      v.rgb_bgr.at<cv::Vec3b>(y, x) = cv::Vec3b(col[2], col[1], col[0]);
      v.label.at<uint8_t>(y, x) = static_cast<uint8_t>(id);
    }
  }
  return v;
}

}  // namespace i2a::goal::testing
