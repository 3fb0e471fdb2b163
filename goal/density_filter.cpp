#include "goal/density_filter.h"

#include <algorithm>
#include <cstdint>

#include "goal/radius_grid.h"

namespace i2a::goal {

std::vector<size_t> dense_points(const std::vector<Eigen::Vector3d>& points, const DensityFilterOptions& options) {
  std::vector<size_t> finite;
  finite.reserve(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    if (points[i].allFinite()) finite.push_back(i);
  }
  if (finite.size() < 10 || !(options.cell > 0.0)) return finite;
  std::vector<uint32_t> counts(points.size(), 0);
  std::vector<uint32_t> sorted(finite.size());
  double cell = options.cell;
  uint32_t median = 0;
  for (int attempt = 0; attempt < 5; ++attempt, cell *= 2.0) {
    const RadiusGrid grid(points, cell);
    for (size_t k = 0; k < finite.size(); ++k) {
      counts[finite[k]] = static_cast<uint32_t>(grid.neighbourhood_count(points[finite[k]]));
      sorted[k] = counts[finite[k]];
    }
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
    median = sorted[sorted.size() / 2];
    if (median >= 16) break;
  }
  const double limit = std::max(static_cast<double>(options.min_count), options.min_share * static_cast<double>(median));
  std::vector<size_t> out;
  out.reserve(finite.size());
  for (size_t i : finite) {
    if (static_cast<double>(counts[i]) >= limit) out.push_back(i);
  }
  return out.size() >= 10 ? out : finite;
}

}  // namespace i2a::goal
