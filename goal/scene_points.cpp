#include "goal/scene_points.h"

#include <string>

namespace i2a::goal {

Result<ScenePoints> make_scene_points(const cv::Mat& rgb_bgr, const cv::Mat& depth_m, const Intrinsics& k,
                                      const RigidTransform& cam_to_world, double far_plane) {
  ScenePoints s;
  I2A_RETURN_IF_ERROR(fill_scene_points(rgb_bgr, depth_m, k, cam_to_world, far_plane, &s));
  return s;
}

Status fill_scene_points(const cv::Mat& rgb_bgr, const cv::Mat& depth_m, const Intrinsics& k, const RigidTransform& cam_to_world, double far_plane,
                         ScenePoints* out) {
  if (rgb_bgr.type() != CV_8UC3) return Status::error("scene: RGB image must be 8-bit, 3 channels");
  if (depth_m.type() != CV_64FC1) return Status::error("scene: depth must be float64 metres (CV_64FC1)");
  if (rgb_bgr.size() != depth_m.size()) {
    return Status::error("scene: RGB is " + std::to_string(rgb_bgr.cols) + "x" + std::to_string(rgb_bgr.rows) + " but depth is " +
                         std::to_string(depth_m.cols) + "x" + std::to_string(depth_m.rows));
  }
  ScenePoints& s = *out;
  s.width = depth_m.cols;
  s.height = depth_m.rows;
  const size_t n = static_cast<size_t>(s.width) * static_cast<size_t>(s.height);
  s.cam.resize(n);
  s.world.resize(n);
  s.rgb.resize(n);
  s.valid.assign(n, 0);
  s.far.assign(n, 0);
  const double far_threshold = far_plane > 0.0 ? far_plane - 1e-3 : 0.0;
  for (int v = 0; v < s.height; ++v) {
    const double* d = depth_m.ptr<double>(v);
    const cv::Vec3b* c = rgb_bgr.ptr<cv::Vec3b>(v);
    for (int u = 0; u < s.width; ++u) {
      const size_t i = s.index(u, v);
      const double z = d[u];
      s.rgb[i] = {c[u][2], c[u][1], c[u][0]};
      if (!(z > 0.0)) {
        // Reused buffers hold the previous image's points: clear them.
        s.cam[i] = s.world[i] = Eigen::Vector3d::Zero();
        continue;
      }
      s.valid[i] = 1;
      s.far[i] = far_plane > 0.0 && d[u] >= far_threshold ? 1 : 0;
      s.cam[i] = k.backproject(u, v, z);
      s.world[i] = cam_to_world.apply(s.cam[i]);
    }
  }
  return Status::ok();
}

PointCloud masked_points(const ScenePoints& s, const cv::Mat& mask, bool world_frame, std::vector<size_t>* pixels) {
  PointCloud out;
  if (pixels) pixels->clear();
  for (int v = 0; v < s.height; ++v) {
    const uint8_t* m = mask.ptr<uint8_t>(v);
    for (int u = 0; u < s.width; ++u) {
      const size_t i = s.index(u, v);
      if (!m[u] || !s.valid[i]) continue;
      out.push_back(world_frame ? s.world[i] : s.cam[i], s.rgb[i]);
      if (pixels) pixels->push_back(i);
    }
  }
  return out;
}

}  // namespace i2a::goal
