// TargetNormals: surface normals of a target cloud, computed on demand (PCA
// of the k nearest neighbours, smallest-variance axis) and cached, for the
// point-to-plane steps of ICP.
//
// One cache serves every ICP run against the same cloud, also runs on
// several threads at once (the registration refines its survivors in
// parallel): a normal is a pure function of its index, so whichever thread
// computes it first publishes it (a per-slot state, compare-and-swap, then
// a release store) and a thread that finds a slot unpublished computes the
// same bits itself. Results therefore never depend on the thread count or
// on the order of requests. The sign of a normal is arbitrary
// (point-to-plane residuals do not depend on it).
//
// The k nearest neighbours come from a fixed-radius grid whose cell is
// sized from the cloud's sampling (radius_grid.h, nearest_k: exact when
// the k-th lies within a cell) and from the KD-tree otherwise; both give
// the same neighbours nearest first, so the normal is the same either way.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "goal/kd_tree.h"
#include "goal/radius_grid.h"

namespace i2a::goal {

class TargetNormals {
 public:
  // min_radius > 0: when the k nearest lie closer than it, the normal is
  // fitted to every point within min_radius instead (a metric
  // neighbourhood: on a densely sampled small object the k nearest span
  // less than the noise, and their plane is the noise's, not the surface's).
  TargetNormals(const KdTree& tree, int k = 8, double min_radius = 0.0);
  // Normals of `indices` (duplicates allowed) into *out, in order;
  // computes (over `threads`) and publishes the ones not cached yet. Safe to
  // call from several threads at once.
  // With `centres`, also each plane's anchor: the metric neighbourhood's
  // centroid where min_radius applied, the point itself elsewhere.
  void lookup(const std::vector<size_t>& indices, int threads, std::vector<Eigen::Vector3d>* out, std::vector<Eigen::Vector3d>* centres = nullptr);
  // How many normals were computed, by any thread (a normal computed by two
  // threads at once counts twice): for tests and profiling.
  size_t computed() const { return computed_.load(std::memory_order_relaxed); }

 private:
  // The normal; the plane's anchor (see lookup) into *centre.
  Eigen::Vector3d compute(size_t i, std::vector<std::pair<double, uint32_t>>* scratch, std::vector<size_t>* nn, Eigen::Vector3d* centre) const;

  const KdTree& tree_;
  int k_;
  double min_radius_;
  std::unique_ptr<RadiusGrid> grid_;  // null when the cloud is too small to need it
  std::vector<Eigen::Vector3d> normals_;
  std::vector<Eigen::Vector3d> centres_;
  // 0 free, 1 being written, 2 published (normals_[i] readable after an
  // acquire load of 2).
  std::unique_ptr<std::atomic<uint8_t>[]> state_;
  std::atomic<size_t> computed_{0};
};

}  // namespace i2a::goal
