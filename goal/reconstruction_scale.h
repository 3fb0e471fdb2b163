// The release's rule for the metric scale of the single-image reconstruction
// (utils/align_with_fp.py): centre the reconstructed cloud on its
// axis-aligned box centre and scale it by
//
//   s = min_i( anchor_OBB_extent[i] / (cloud_AABB_extent[i] + 1e-8) ) * scale_2
//
// where the anchor's oriented box comes from its observed points (metres)
// and the cloud's axis-aligned box from the reconstruction's own frame. The
// element-wise ratio pairs box axes that need not correspond; scale_2 is a
// per-task factor tuned by hand. Kept because the policy was trained on
// goals built this way.
//
// Open3D's oriented box runs PCA on the points' convex hull and orders the
// extents by decreasing variance; here PCA runs on all points, same order.
// The two agree unless two variances are nearly equal.
#pragma once

#include <vector>

#include <Eigen/Core>

namespace i2a::goal {

// Extents along the principal axes, largest-variance axis first.
Eigen::Vector3d oriented_box_extent(const std::vector<Eigen::Vector3d>& points);

double release_scale(const std::vector<Eigen::Vector3d>& anchor_points, const std::vector<Eigen::Vector3d>& cloud_points, double scale2);

}  // namespace i2a::goal
