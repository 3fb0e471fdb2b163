#include "goal/radius_grid.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>

namespace i2a::goal {

RadiusGrid::RadiusGrid(const std::vector<Eigen::Vector3d>& points, double radius, const NearestSearch* fallback)
    : points_(&points), fallback_(fallback), radius_(radius) {
  if (!(radius > 0.0) || !std::isfinite(radius)) std::abort();  // programming error: callers pass a validated positive bound
  // Non-finite points are left out: they are no query's neighbour.
  Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero();
  bool any = false;
  for (const Eigen::Vector3d& p : points) {
    if (!p.allFinite()) continue;
    lo = any ? lo.cwiseMin(p) : p;
    hi = any ? hi.cwiseMax(p) : p;
    any = true;
  }
  const Eigen::Vector3d extent = hi - lo;
  cell_ = radius;
  const auto cells_for = [&](double cell) {
    const double n = (std::floor(extent.x() / cell) + 1.0) * (std::floor(extent.y() / cell) + 1.0) * (std::floor(extent.z() / cell) + 1.0);
    return n;
  };
  while (cells_for(cell_) > static_cast<double>(kMaxCells)) cell_ *= 1.25;
  inv_cell_ = 1.0 / cell_;
  origin_ = lo;
  nx_ = static_cast<int64_t>(std::floor(extent.x() * inv_cell_)) + 1;
  ny_ = static_cast<int64_t>(std::floor(extent.y() * inv_cell_)) + 1;
  nz_ = static_cast<int64_t>(std::floor(extent.z() * inv_cell_)) + 1;
  const auto cell_of = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d c = (p - origin_) * inv_cell_;
    const int64_t ix = std::clamp<int64_t>(static_cast<int64_t>(c.x()), 0, nx_ - 1);
    const int64_t iy = std::clamp<int64_t>(static_cast<int64_t>(c.y()), 0, ny_ - 1);
    const int64_t iz = std::clamp<int64_t>(static_cast<int64_t>(c.z()), 0, nz_ - 1);
    return static_cast<size_t>((ix * ny_ + iy) * nz_ + iz);
  };
  // Counting sort, stable in point index.
  start_.assign(static_cast<size_t>(nx_ * ny_ * nz_) + 1, 0);
  constexpr uint32_t kSkip = std::numeric_limits<uint32_t>::max();
  std::vector<uint32_t> cell(points.size(), kSkip);
  size_t kept = 0;
  for (size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) continue;
    cell[i] = static_cast<uint32_t>(cell_of(points[i]));
    ++start_[cell[i] + 1];
    ++kept;
  }
  for (size_t k = 1; k < start_.size(); ++k) start_[k] += start_[k - 1];
  std::vector<uint32_t> fill(start_.begin(), start_.end() - 1);
  sorted_.resize(kept);
  for (size_t i = 0; i < points.size(); ++i) {
    if (cell[i] == kSkip) continue;
    const Eigen::Vector3d& p = points[i];
    sorted_[fill[cell[i]]++] = {p.x(), p.y(), p.z(), static_cast<uint32_t>(i)};
  }
}

RadiusGrid::Block RadiusGrid::block_around(const Eigen::Vector3d& c) const {
  const auto range = [](double v, int64_t n, int64_t* lo, int64_t* hi) {
    const int64_t i = static_cast<int64_t>(std::floor(v));
    *lo = std::max<int64_t>(0, i - 1);
    *hi = std::min<int64_t>(n - 1, i + 1);
  };
  Block b{};
  range(c.x(), nx_, &b.x0, &b.x1);
  range(c.y(), ny_, &b.y0, &b.y1);
  range(c.z(), nz_, &b.z0, &b.z1);
  return b;
}

RadiusGrid::Gaps RadiusGrid::gaps_of(const Block& b, const Eigen::Vector3d& c) {
  const auto axis = [](double v, int64_t lo, int64_t hi, double* out) {
    for (int64_t i = lo; i <= hi; ++i) {
      const double below = static_cast<double>(i) - v, above = v - static_cast<double>(i + 1);
      const double gap = std::max(0.0, std::max(below, above) - 1e-9);
      out[i - lo] = gap * gap;
    }
  };
  Gaps g{};
  axis(c.x(), b.x0, b.x1, g.x);
  axis(c.y(), b.y0, b.y1, g.y);
  axis(c.z(), b.z0, b.z1, g.z);
  return g;
}

void RadiusGrid::nearest(const Eigen::Vector3d& q, size_t* index, double* squared_distance) const {
  if (fallback_ == nullptr) std::abort();  // programming error: unbounded query without a fallback
  fallback_->nearest(q, index, squared_distance);
}

size_t RadiusGrid::neighbourhood_count(const Eigen::Vector3d& q) const {
  if (sorted_.empty()) return 0;
  const Eigen::Vector3d c = (q - origin_) * inv_cell_;
  if (!(c.x() >= -1.0 && c.y() >= -1.0 && c.z() >= -1.0 && c.x() < static_cast<double>(nx_ + 1) && c.y() < static_cast<double>(ny_ + 1) &&
        c.z() < static_cast<double>(nz_ + 1))) {
    return 0;
  }
  const auto [x0, x1, y0, y1, z0, z1] = block_around(c);
  size_t count = 0;
  for (int64_t x = x0; x <= x1; ++x) {
    for (int64_t y = y0; y <= y1; ++y) {
      const size_t column = static_cast<size_t>((x * ny_ + y) * nz_);
      count += start_[column + static_cast<size_t>(z1) + 1] - start_[column + static_cast<size_t>(z0)];
    }
  }
  return count;
}

bool RadiusGrid::nearest_k(const Eigen::Vector3d& q, size_t k, std::vector<std::pair<double, uint32_t>>* scratch, std::vector<size_t>* out) const {
  if (sorted_.empty() || k == 0) return false;
  const Eigen::Vector3d c = (q - origin_) * inv_cell_;
  if (!(c.x() >= 0.0 && c.y() >= 0.0 && c.z() >= 0.0 && c.x() < static_cast<double>(nx_) && c.y() < static_cast<double>(ny_) &&
        c.z() < static_cast<double>(nz_))) {
    return false;  // outside the points' box (NaN included): the block bound below would not hold
  }
  // Every point outside the block is at least one cell from q (q's cell is
  // the block's centre, or the block reaches the grid's border where no
  // point lies beyond), so the answer is exact when k points lie within a
  // cell (the margin covers rounding in the cell arithmetic); only those
  // are kept as candidates (a sixth of the block's volume).
  const double reach2 = cell_ * cell_ * (1.0 - 1e-9);
  scratch->clear();
  // Cells whose box lies a cell or more away hold no candidate.
  const Block b = block_around(c);
  const double one = 1.0;
  const int64_t none[3] = {-1, -1, -1};
  for_each_near(b, gaps_of(b, c), &one, none, [&](const Entry& p) {
    const double dx = q.x() - p.x, dy = q.y() - p.y, dz = q.z() - p.z;
    const double d2 = dx * dx + dy * dy + dz * dz;
    if (d2 < reach2) scratch->emplace_back(d2, p.index);
  });
  if (scratch->size() < k) return false;
  const auto kth = scratch->begin() + static_cast<std::ptrdiff_t>(k);
  std::nth_element(scratch->begin(), kth - 1, scratch->end());
  std::sort(scratch->begin(), kth);
  out->clear();
  for (auto it = scratch->begin(); it != kth; ++it) out->push_back(it->second);
  return true;
}

bool RadiusGrid::nearest_within(const Eigen::Vector3d& q, double max_squared_distance, size_t* index, double* squared_distance) const {
  if (max_squared_distance > radius_ * radius_) {
    if (fallback_ == nullptr) std::abort();  // programming error: bound beyond the grid without a fallback
    // A point within the radius, when there is one, is the nearest of all:
    // the grid finds it faster than the fallback, which answers the rest.
    if (nearest_within(q, radius_ * radius_, index, squared_distance)) return true;
    return fallback_->nearest_within(q, max_squared_distance, index, squared_distance);
  }
  if (sorted_.empty()) return false;
  const Eigen::Vector3d c = (q - origin_) * inv_cell_;
  // A query more than a cell outside the points' box has no point within
  // the bound (this also keeps the cell arithmetic in range, NaN included).
  if (!(c.x() >= -1.0 && c.y() >= -1.0 && c.z() >= -1.0 && c.x() < static_cast<double>(nx_ + 1) && c.y() < static_cast<double>(ny_ + 1) &&
        c.z() < static_cast<double>(nz_ + 1))) {
    return false;
  }
  // Points are clamped into the border cells, so border cells are searched
  // whenever the query is within a cell of them.
  double best = max_squared_distance;
  uint32_t best_index = std::numeric_limits<uint32_t>::max();
  bool found = false;
  // Cells whose box lies farther than the best so far cannot hold a nearer
  // point or an equal one (their points are strictly farther), so they are
  // skipped; the query's own cell comes first, where the best usually is.
  const Block b = block_around(c);
  const Gaps g = gaps_of(b, c);
  double limit2 = best * inv_cell_ * inv_cell_;
  const auto visit = [&](const Entry& p) {
    const double dx = q.x() - p.x, dy = q.y() - p.y, dz = q.z() - p.z;
    const double d2 = dx * dx + dy * dy + dz * dz;
    // Strictly within the bound, as the interface says; ties go to the
    // lowest index whatever the cell order.
    if (d2 < best || (found && d2 == best && p.index < best_index)) {
      best = d2;
      best_index = p.index;
      found = true;
      limit2 = best * inv_cell_ * inv_cell_;
    }
  };
  const auto own = [&](double v, int64_t n) { return std::clamp<int64_t>(static_cast<int64_t>(std::floor(v)), 0, n - 1); };
  const int64_t ox = own(c.x(), nx_), oy = own(c.y(), ny_), oz = own(c.z(), nz_);
  const Block mine{ox, ox, oy, oy, oz, oz};
  const int64_t none[3] = {-1, -1, -1}, own_cell[3] = {ox, oy, oz};
  for_each_near(mine, gaps_of(mine, c), &limit2, none, visit);
  for_each_near(b, g, &limit2, own_cell, visit);
  if (!found) return false;
  *index = best_index;
  *squared_distance = best;
  return true;
}

}  // namespace i2a::goal
