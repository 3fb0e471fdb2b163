// Rendering of a point set into a point image at the policy's resolution.
//
// Each camera-frame point is projected with `k` (u = round(x fx/z + cx),
// round half to even, the release's rule) into a width x height image. With
// the depth test, the nearest point (smallest z) wins a pixel and equal z
// keeps the earlier point, so the result does not depend on anything but the
// point order. Without it, the last point written wins: the release's
// project_ply_to_dense_image.py, kept for comparison. Pixels no point reaches
// stay empty: RGB 0, xyz 0 (the release's convention for "no point").
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "goal/camera.h"
#include "goal/point_cloud.h"

namespace i2a::goal {

struct PointImage {
  cv::Mat rgb;                    // CV_8UC3, RGB order (not BGR)
  cv::Mat xyz;                    // CV_32FC3, the `values` of the winning point
  cv::Mat depth;                  // CV_32FC1, camera z of the winning point, 0 = empty
  std::vector<int64_t> winner;    // per pixel, index of the winning point, -1 = empty
  size_t filled = 0;
};

// cam: camera-frame points (projection, depth test); values: what the
// point image stores per pixel (e.g. world coordinates); colors: RGB.
PointImage render_point_image(const std::vector<Eigen::Vector3d>& cam, const std::vector<Eigen::Vector3d>& values,
                              const std::vector<Rgb8>& colors, const Intrinsics& k, int width, int height, bool depth_test);

}  // namespace i2a::goal
