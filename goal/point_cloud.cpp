#include "goal/point_cloud.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

namespace i2a::goal {

Aabb compute_aabb(const std::vector<Eigen::Vector3d>& points) {
  Aabb box;
  if (points.empty()) return box;
  box.min = points[0];
  box.max = points[0];
  for (const Eigen::Vector3d& p : points) {
    box.min = box.min.cwiseMin(p);
    box.max = box.max.cwiseMax(p);
  }
  return box;
}

Eigen::Vector3d compute_centroid(const std::vector<Eigen::Vector3d>& points) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : points) sum += p;
  return points.empty() ? sum : Eigen::Vector3d(sum / static_cast<double>(points.size()));
}

PointCloud select(const PointCloud& cloud, const std::vector<size_t>& indices) {
  PointCloud out;
  out.points.reserve(indices.size());
  const bool colors = cloud.has_colors();
  if (colors) out.colors.reserve(indices.size());
  for (size_t i : indices) {
    out.points.push_back(cloud.points[i]);
    if (colors) out.colors.push_back(cloud.colors[i]);
  }
  return out;
}

std::vector<size_t> voxel_subsample(const std::vector<Eigen::Vector3d>& points, double voxel) {
  std::vector<size_t> out;
  if (points.empty() || !(voxel > 0.0)) {
    out.reserve(points.size());
    for (size_t i = 0; i < points.size(); ++i) out.push_back(i);
    return out;
  }
  // Key = packed integer voxel coordinates; the map only groups, the output
  // order comes from sorting indices, so hashing order never leaks out.
  struct Best {
    size_t index;
    double d2;
  };
  std::unordered_map<uint64_t, Best> best;
  best.reserve(points.size());
  const double inv = 1.0 / voxel;
  for (size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3d& p = points[i];
    const double fx = std::floor(p.x() * inv), fy = std::floor(p.y() * inv), fz = std::floor(p.z() * inv);
    // Clamped before the cast so that huge coordinates cannot overflow; far
    // points then share edge voxels, which only merges them.
    const auto pack = [](double v) {
      v = std::clamp(v, -1.0e15, 1.0e15);
      return static_cast<uint64_t>(static_cast<int64_t>(v) + (int64_t{1} << 20)) & 0x1FFFFFu;
    };
    const uint64_t key = (pack(fx) << 42) | (pack(fy) << 21) | pack(fz);
    const Eigen::Vector3d c((fx + 0.5) * voxel, (fy + 0.5) * voxel, (fz + 0.5) * voxel);
    const double d2 = (p - c).squaredNorm();
    auto [it, inserted] = best.try_emplace(key, Best{i, d2});
    if (!inserted && d2 < it->second.d2) it->second = Best{i, d2};
  }
  out.reserve(best.size());
  for (const auto& kv : best) out.push_back(kv.second.index);
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<size_t> stride_subsample(size_t n, size_t max_points) {
  std::vector<size_t> out;
  if (n == 0 || max_points == 0) return out;
  const size_t k = (n + max_points - 1) / max_points;
  out.reserve(n / k + 1);
  for (size_t i = 0; i < n; i += k) out.push_back(i);
  return out;
}

}  // namespace i2a::goal
