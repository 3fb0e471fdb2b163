// Sparse clutter (sensor outliers, stray reconstruction points) removed from
// a cloud before it is fitted, the same way for the source and the target
// of a registration: a point is kept when its neighbourhood (the 3x3x3
// cells of a grid around it) holds at least `min_share` of the median
// neighbourhood's count. The cell starts at `cell` and doubles (at most
// four times) until the median neighbourhood holds at least 16 points, so
// that the test adapts to the sampling density. O(n), deterministic.
#pragma once

#include <cstddef>
#include <vector>

#include <Eigen/Core>

namespace i2a::goal {

struct DensityFilterOptions {
  double cell = 0.005;     // metres, first cell size
  double min_share = 0.2;  // of the median neighbourhood count
  size_t min_count = 3;    // and at least this many (the point itself included)
};

// Indices (ascending) of the finite points that are not isolated; all
// finite points when fewer than 10 would be kept.
std::vector<size_t> dense_points(const std::vector<Eigen::Vector3d>& points, const DensityFilterOptions& options);

}  // namespace i2a::goal
