// TargetNormals: surface normals of a target cloud, computed on demand (PCA
// of the k nearest neighbours, smallest-variance axis) and cached, for the
// point-to-plane steps of ICP.
//
// ensure() computes the normals of a list of indices (duplicates allowed)
// that are not cached yet, in parallel over the distinct missing indices;
// each slot is written once by one thread and every normal is a pure
// function of its index, so the cache content never depends on the thread
// count or on the order of requests. The sign of a normal is arbitrary
// (point-to-plane residuals do not depend on it).
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "goal/kd_tree.h"

namespace i2a::goal {

class TargetNormals {
 public:
  TargetNormals(const KdTree& tree, int k = 8) : tree_(tree), k_(k), normals_(tree.size()), done_(tree.size(), 0) {}
  void ensure(const std::vector<size_t>& indices, int threads);
  const Eigen::Vector3d& normal(size_t i) const { return normals_[i]; }

 private:
  const KdTree& tree_;
  int k_;
  std::vector<Eigen::Vector3d> normals_;
  std::vector<uint8_t> done_;
  std::vector<size_t> missing_;
};

}  // namespace i2a::goal
