// World-frame point cloud of a real RLBench scene from ../shared (the front
// camera's depth PNG of the Imagine2Act release), for the safety tests and
// the benchmark. Camera model and depth encoding as the fixture's README
// gives them: fx = fy = -(W/2)/tan(20 deg), cx = cy = W/2, depth =
// ((R*256 + G)*256 + B) / (2^24 - 1) * (4.50 - 0.01) + 0.01, and the
// release's camera-to-world extrinsic. Pixels at the far plane are dropped.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/imgcodecs.hpp>

#include "robot/joint_types.h"
#include "tests/test_paths.h"

namespace i2a::safety::testing {

inline std::string rlbench_dir() { return i2a::testing::shared_dir() + "/fixtures/rlbench-imagine2act"; }

// Empty when the file cannot be read (the caller skips with a message).
inline std::vector<Eigen::Vector3d> rlbench_scene_cloud(const std::string& depth_png, int stride = 1) {
  const cv::Mat raw = cv::imread(depth_png, cv::IMREAD_COLOR);  // BGR
  std::vector<Eigen::Vector3d> cloud;
  if (raw.empty() || raw.type() != CV_8UC3 || raw.cols != raw.rows) return cloud;
  const int w = raw.cols;
  const double f = -(w / 2.0) / std::tan(20.0 * 3.14159265358979323846 / 180.0);
  const double c = w / 2.0;
  Eigen::Matrix4d ext;
  ext << 1.19209290e-07, -4.22617942e-01, -9.06307936e-01, 1.34999919e+00, -1.00000000e+00, -5.96046448e-07,
      1.49011612e-07, 3.71546562e-08, -5.66244125e-07, 9.06307936e-01, -4.22617912e-01, 1.57999933e+00, 0, 0, 0, 1;
  for (int v = 0; v < w; v += stride) {
    for (int u = 0; u < w; u += stride) {
      const cv::Vec3b bgr = raw.at<cv::Vec3b>(v, u);
      const double code = (static_cast<double>(bgr[2]) * 256.0 + bgr[1]) * 256.0 + bgr[0];
      const double z = code / 16777215.0 * (4.50 - 0.01) + 0.01;
      if (z >= 4.49) continue;  // background at the far plane
      const Eigen::Vector4d cam((u - c) * z / f, (v - c) * z / f, z, 1.0);
      cloud.push_back((ext * cam).head<3>());
    }
  }
  return cloud;
}

// The arm's state in these scene images: the release does not record it; a
// grid search over joints 2, 4 and 6 (others 0, joint 7 at pi/4) for the
// most cloud points inside the arm's volumes at the default base, among
// states free of self-collision, gives the arm upright with the forearm
// folded back (docs/safety.md). An estimate, not the recorded state.
inline robot::JointVector rlbench_scene_q0() { return {0.0, 0.30, 0.0, -2.70, 0.0, 0.60, 0.785}; }

}  // namespace i2a::safety::testing
