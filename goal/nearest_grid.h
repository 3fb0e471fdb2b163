// NearestGrid: constant-time approximate nearest-neighbour lookup for the
// coarse stages of registration.
//
// A regular grid over the target's bounding box (padded by `padding` of its
// largest extent) stores, per cell, the index of the target point nearest to
// the cell centre, found by seeding occupied cells and propagating indices
// in one forward and one backward raster pass over the 26-neighbourhood
// (a vector distance transform). A query returns the point stored for its
// cell (queries outside the box use the nearest boundary cell) and the
// exact squared distance to that point. The answer is within about one cell
// diagonal of the true nearest neighbour: good enough to steer coarse ICP,
// never used for final figures. Deterministic; build is O(cells).
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "goal/nearest_search.h"

namespace i2a::goal {

class NearestGrid final : public NearestSearch {
 public:
  // `cells_long_axis` cells along the box's longest side (others scaled).
  NearestGrid(const std::vector<Eigen::Vector3d>& points, int cells_long_axis, double padding = 0.25);

  size_t size() const override { return points_->size(); }
  const std::vector<Eigen::Vector3d>& points() const override { return *points_; }
  void nearest(const Eigen::Vector3d& q, size_t* index, double* squared_distance) const override;
  double cell_size() const { return cell_; }

 private:
  const std::vector<Eigen::Vector3d>* points_;
  Eigen::Vector3d origin_;
  double cell_ = 1.0;
  int nx_ = 1, ny_ = 1, nz_ = 1;
  struct Cell {
    Eigen::Vector3f point;  // copy of the stored point, so that the build
    uint32_t index;         // pass does not chase indices into the cloud
  };
  std::vector<Cell> cells_;
};

}  // namespace i2a::goal
