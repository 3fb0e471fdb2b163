// KdTree: nearest-neighbour queries over a fixed set of 3D points (nanoflann,
// exact search, no approximation).
//
// The tree keeps a pointer to the caller's point vector, which must outlive
// it and stay unchanged. Queries are const and safe to run from several
// threads at once; results do not depend on the number of threads or the
// query order, because each query is answered independently by the same
// deterministic tree.
#pragma once

#include <cstddef>
#include <memory>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "goal/nearest_search.h"

namespace i2a::goal {

class KdTree final : public NearestSearch {
 public:
  explicit KdTree(const std::vector<Eigen::Vector3d>& points);
  ~KdTree();
  KdTree(const KdTree&) = delete;
  KdTree& operator=(const KdTree&) = delete;

  size_t size() const override;
  const std::vector<Eigen::Vector3d>& points() const override;

  // Index and squared distance of the nearest point (exact).
  void nearest(const Eigen::Vector3d& q, size_t* index, double* squared_distance) const override;
  bool nearest_within(const Eigen::Vector3d& q, double max_squared_distance, size_t* index, double* squared_distance) const override;

  // Distance to the k-th nearest point (k >= 1; the query point itself
  // counts when it belongs to the set).
  double kth_distance(const Eigen::Vector3d& q, size_t k) const;

  // Indices of the k nearest points (k <= 32), nearest first.
  void knn(const Eigen::Vector3d& q, size_t k, std::vector<size_t>* out) const;

  // All points within `radius` (inclusive), as (index, squared distance),
  // in ascending index order.
  void radius(const Eigen::Vector3d& q, double radius, std::vector<std::pair<size_t, double>>* out) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace i2a::goal
