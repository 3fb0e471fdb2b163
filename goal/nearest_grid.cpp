#include "goal/nearest_grid.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "goal/parallel_for.h"
#include "goal/point_cloud.h"

namespace i2a::goal {

void nearest_all(const NearestSearch& search, const std::vector<Eigen::Vector3d>& queries, const std::vector<size_t>* subset,
                 const Eigen::Matrix3d& R, const Eigen::Vector3d& t, int threads, std::vector<size_t>* index,
                 std::vector<double>* squared_distance, double max_distance) {
  const size_t n = subset ? subset->size() : queries.size();
  index->resize(n);
  squared_distance->resize(n);
  const double bound2 = max_distance * max_distance;
  parallel_for(n, threads, [&](size_t b, size_t e) {
    for (size_t i = b; i < e; ++i) {
      const Eigen::Vector3d q = R * queries[subset ? (*subset)[i] : i] + t;
      if (max_distance > 0.0) {
        if (!search.nearest_within(q, bound2, &(*index)[i], &(*squared_distance)[i])) {
          (*index)[i] = kNoNeighbour;
          (*squared_distance)[i] = std::numeric_limits<double>::infinity();
        }
      } else {
        search.nearest(q, &(*index)[i], &(*squared_distance)[i]);
      }
    }
  });
}

NearestGrid::NearestGrid(const std::vector<Eigen::Vector3d>& points, int cells_long_axis, double padding) : points_(&points) {
  constexpr uint32_t kNone = std::numeric_limits<uint32_t>::max();
  const Aabb box = compute_aabb(points);
  const double longest = std::max(box.extent().maxCoeff(), 1e-9);
  const double pad = padding * longest;
  origin_ = box.min - Eigen::Vector3d::Constant(pad);
  const Eigen::Vector3d span = box.extent() + Eigen::Vector3d::Constant(2.0 * pad);
  cell_ = (longest + 2.0 * pad) / std::max(cells_long_axis, 2);
  nx_ = std::max(1, static_cast<int>(std::ceil(span.x() / cell_)));
  ny_ = std::max(1, static_cast<int>(std::ceil(span.y() / cell_)));
  nz_ = std::max(1, static_cast<int>(std::ceil(span.z() / cell_)));
  const size_t cells = static_cast<size_t>(nx_) * static_cast<size_t>(ny_) * static_cast<size_t>(nz_);
  cells_.assign(cells, Cell{Eigen::Vector3f::Zero(), kNone});
  // Distances are evaluated in float relative to the grid origin: this is a
  // coarse structure, and float halves the memory traffic of the passes.
  std::vector<float> best(cells, std::numeric_limits<float>::infinity());
  const float c = static_cast<float>(cell_);
  const auto centre = [c](int x, int y, int z) { return Eigen::Vector3f((static_cast<float>(x) + 0.5f) * c, (static_cast<float>(y) + 0.5f) * c, (static_cast<float>(z) + 0.5f) * c); };
  const auto cell_of = [this](int x, int y, int z) {
    return (static_cast<size_t>(z) * static_cast<size_t>(ny_) + static_cast<size_t>(y)) * static_cast<size_t>(nx_) + static_cast<size_t>(x);
  };
  // Seeds: each occupied cell keeps the point nearest its centre.
  for (size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3d g = (points[i] - origin_) / cell_;
    const int x = std::clamp(static_cast<int>(g.x()), 0, nx_ - 1);
    const int y = std::clamp(static_cast<int>(g.y()), 0, ny_ - 1);
    const int z = std::clamp(static_cast<int>(g.z()), 0, nz_ - 1);
    const size_t k = cell_of(x, y, z);
    const Eigen::Vector3f p = (points[i] - origin_).cast<float>();
    const float d2 = (p - centre(x, y, z)).squaredNorm();
    if (d2 < best[k]) {
      best[k] = d2;
      cells_[k] = Cell{p, static_cast<uint32_t>(i)};
    }
  }
  // Two raster passes over the 13 already-visited neighbours each; a cell
  // adopts a neighbour's point if it is nearer (ties: lower index).
  const auto relax = [&](int x, int y, int z, int dir) {
    const size_t k = cell_of(x, y, z);
    const Eigen::Vector3f p = centre(x, y, z);
    for (int dz = -1; dz <= 1; ++dz) {
      const int Z = z + dz;
      if (Z < 0 || Z >= nz_) continue;
      for (int dy = -1; dy <= 1; ++dy) {
        const int Y = y + dy;
        if (Y < 0 || Y >= ny_) continue;
        for (int dx = -1; dx <= 1; ++dx) {
          const int order = (dz * 3 + dy) * 3 + dx;
          if (order * dir >= 0) continue;
          const int X = x + dx;
          if (X < 0 || X >= nx_) continue;
          const Cell& cand = cells_[cell_of(X, Y, Z)];
          if (cand.index == kNone || cand.index == cells_[k].index) continue;
          const float d2 = (cand.point - p).squaredNorm();
          if (d2 < best[k] || (d2 == best[k] && cand.index < cells_[k].index)) {
            best[k] = d2;
            cells_[k] = cand;
          }
        }
      }
    }
  };
  for (int z = 0; z < nz_; ++z)
    for (int y = 0; y < ny_; ++y)
      for (int x = 0; x < nx_; ++x) relax(x, y, z, +1);
  for (int z = nz_ - 1; z >= 0; --z)
    for (int y = ny_ - 1; y >= 0; --y)
      for (int x = nx_ - 1; x >= 0; --x) relax(x, y, z, -1);
}

void NearestGrid::nearest(const Eigen::Vector3d& q, size_t* index, double* squared_distance) const {
  const Eigen::Vector3d g = (q - origin_) / cell_;
  // NaN-safe clamping: comparisons against NaN fall to the lower bound.
  const auto clampi = [](double v, int n) { return v >= 0.0 ? std::min(static_cast<int>(std::min(v, 1e9)), n - 1) : 0; };
  const int x = clampi(g.x(), nx_), y = clampi(g.y(), ny_), z = clampi(g.z(), nz_);
  const uint32_t i = cells_[(static_cast<size_t>(z) * static_cast<size_t>(ny_) + static_cast<size_t>(y)) * static_cast<size_t>(nx_) + static_cast<size_t>(x)].index;
  *index = i;
  *squared_distance = ((*points_)[i] - q).squaredNorm();
}

}  // namespace i2a::goal
