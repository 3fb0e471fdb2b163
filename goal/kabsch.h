// Kabsch / Umeyama fit of a rigid motion to known correspondences, and the
// release's random-pair variant kept for comparison.
//
// kabsch(src, dst) minimises sum_i w_i |R src_i + t - dst_i|^2 over proper
// rotations (det R = +1): R = V diag(1, 1, det(V U^T)) U^T from the SVD of
// the weighted cross-covariance. Fails (error value) for fewer than three
// correspondences, mismatched sizes, non-positive total weight or a
// rank-deficient configuration (all points collinear), where R is not
// determined.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "common/status.h"
#include "goal/rigid_transform.h"

namespace i2a::goal {

Result<RigidTransform> kabsch(const std::vector<Eigen::Vector3d>& src, const std::vector<Eigen::Vector3d>& dst,
                              const std::vector<double>* weights = nullptr);

// The release's T_obj estimator (utils/compute_rigid_transform_from_masks.py):
// when the sets differ in size, both are cut to the smaller size by drawing
// indices at random without replacement (seeded here), then point i of one
// set is paired with point i of the other, whatever they are, and a Kabsch
// fit centred at the source mean is returned in the centroid convention
// (t = mean(dst) - mean(src)). It is only right when the sets happen to
// correspond; it exists to be measured against, not used.
Result<RigidTransform> release_random_pair_kabsch(const std::vector<Eigen::Vector3d>& src,
                                                  const std::vector<Eigen::Vector3d>& dst, uint64_t seed);

}  // namespace i2a::goal
