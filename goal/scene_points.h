// ScenePoints: the initial RGB-D view as an organised point image.
//
// One entry per pixel, row-major (index = v * width + u): camera-frame point
// (metres; x = (u - cx) z / fx, y = (v - cy) z / fy, z = depth), world-frame
// point (camera-to-world extrinsic applied), RGB colour, and a validity flag
// (depth > 0, as the release keeps z > 0). Pixels at RLBench's far plane are
// valid (they are the scene's background) but flagged `far` so that plane
// fitting and clustering can ignore them.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "common/status.h"
#include "goal/camera.h"
#include "goal/point_cloud.h"
#include "goal/rigid_transform.h"

namespace i2a::goal {

struct ScenePoints {
  int width = 0, height = 0;
  std::vector<Eigen::Vector3d> cam;
  std::vector<Eigen::Vector3d> world;
  std::vector<Rgb8> rgb;
  std::vector<uint8_t> valid;  // depth > 0
  std::vector<uint8_t> far;    // depth at or beyond far_plane (if > 0)

  size_t index(int u, int v) const { return static_cast<size_t>(v) * static_cast<size_t>(width) + static_cast<size_t>(u); }
};

// rgb: CV_8UC3 in BGR order (cv::imread); depth: CV_64FC1 metres. Sizes
// must match. far_plane <= 0 disables the far flag.
Result<ScenePoints> make_scene_points(const cv::Mat& rgb_bgr, const cv::Mat& depth_m, const Intrinsics& k,
                                      const RigidTransform& cam_to_world, double far_plane);
// The same into `out`, reusing its buffers: no allocation when they already
// hold an image of this size (goal_workspace.h).
Status fill_scene_points(const cv::Mat& rgb_bgr, const cv::Mat& depth_m, const Intrinsics& k, const RigidTransform& cam_to_world, double far_plane,
                         ScenePoints* out);

// Valid points of a mask (CV_8UC1, 1 = selected) as a cloud in camera or
// world frame; `pixels` receives their pixel indices when non-null.
PointCloud masked_points(const ScenePoints& s, const cv::Mat& mask, bool world_frame, std::vector<size_t>* pixels = nullptr);

}  // namespace i2a::goal
