// RadiusGrid: exact nearest neighbour within a fixed radius, in constant
// time. Registration scores every candidate pose by bounded queries (is
// there a target point within the inlier distance?); a KD-tree answers
// those in O(log n) with scattered memory reads. Here the points are
// counting-sorted into a dense grid of cells at least the radius wide, so
// the answer lies in the 3x3x3 cells around the query's, and the three
// cells of each z-column are contiguous: nine contiguous runs per query.
//
// Exact: among the points strictly within the bound, the nearest; ties go
// to the lowest index. The grid has at most kMaxCells cells (cells grow
// beyond the radius for very large clouds: still exact, only slower).
// Bounds larger than the radius are answered by the grid when a point lies
// within the radius (then it is the nearest of all) and by `fallback`
// otherwise; unbounded queries go to `fallback` (which must then be given). Immutable after construction; safe to query
// from several threads. Deterministic.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "goal/nearest_search.h"

namespace i2a::goal {

class RadiusGrid final : public NearestSearch {
 public:
  static constexpr int64_t kMaxCells = int64_t{1} << 22;

  RadiusGrid(const std::vector<Eigen::Vector3d>& points, double radius, const NearestSearch* fallback = nullptr);

  size_t size() const override { return points_->size(); }
  const std::vector<Eigen::Vector3d>& points() const override { return *points_; }
  double radius() const { return radius_; }
  double cell_size() const { return cell_; }
  // Unbounded: the fallback's answer (aborts without a fallback: a
  // programming error, not an input error).
  void nearest(const Eigen::Vector3d& q, size_t* index, double* squared_distance) const override;
  bool nearest_within(const Eigen::Vector3d& q, double max_squared_distance, size_t* index, double* squared_distance) const override;
  // Points in the 3x3x3 cells around q's (q's own point included when q is
  // one): a local density in nine subtractions (density_filter.h).
  size_t neighbourhood_count(const Eigen::Vector3d& q) const;
  // The k nearest points (nearest first, equal distances by index) when
  // they are certain to lie in the 3x3x3 cells around q's: every point
  // outside them is at least a cell away, so the answer is exact when the
  // k-th lies strictly closer than that. false (out untouched) otherwise,
  // or when fewer than k points are there: ask an exact search instead.
  // `scratch` holds the candidates (reused across calls).
  bool nearest_k(const Eigen::Vector3d& q, size_t k, std::vector<std::pair<double, uint32_t>>* scratch, std::vector<size_t>* out) const;

 private:
  struct Entry {
    double x, y, z;
    uint32_t index;
  };
  // The cells within one of the cell holding grid coordinate c (q - origin
  // in cells), clamped to the grid: inclusive index ranges per axis.
  struct Block {
    int64_t x0, x1, y0, y1, z0, z1;
  };
  Block block_around(const Eigen::Vector3d& c) const;
  // Squared distance, in cells, from grid coordinate c to the box of each
  // of the block's cells along one axis (index 0: the block's first cell),
  // shrunk by a hair so that rounding never makes it exceed the true
  // distance of a point in that cell.
  struct Gaps {
    double x[3], y[3], z[3];
  };
  static Gaps gaps_of(const Block& b, const Eigen::Vector3d& c);
  // Calls visit(entry) for every point in the block's cells, but the cell
  // `skip` (grid coordinates; none when outside the block), whose box lies
  // within sqrt(*limit2) cells of c (limit2 is re-read per cell: the
  // visitor may lower it).
  template <typename Visit>
  void for_each_near(const Block& b, const Gaps& g, const double* limit2, const int64_t (&skip)[3], Visit&& visit) const {
    for (int64_t x = b.x0; x <= b.x1; ++x) {
      for (int64_t y = b.y0; y <= b.y1; ++y) {
        const double gxy = g.x[x - b.x0] + g.y[y - b.y0];
        if (gxy > *limit2) continue;
        const size_t column = static_cast<size_t>((x * ny_ + y) * nz_);
        for (int64_t z = b.z0; z <= b.z1; ++z) {
          if (gxy + g.z[z - b.z0] > *limit2 || (x == skip[0] && y == skip[1] && z == skip[2])) continue;
          const uint32_t first = start_[column + static_cast<size_t>(z)];
          const uint32_t end = start_[column + static_cast<size_t>(z) + 1];
          for (uint32_t m = first; m < end; ++m) visit(sorted_[m]);
        }
      }
    }
  }

  const std::vector<Eigen::Vector3d>* points_;
  const NearestSearch* fallback_;
  double radius_ = 0.0, cell_ = 0.0, inv_cell_ = 0.0;
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  int64_t nx_ = 0, ny_ = 0, nz_ = 0;
  std::vector<uint32_t> start_;  // per cell (x-major, z fastest), + 1 sentinel
  std::vector<Entry> sorted_;    // points by cell, by index within a cell
};

}  // namespace i2a::goal
