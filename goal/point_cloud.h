// PointCloud: xyz in metres (or the source's own units for reconstruction
// clouds) plus optional 8-bit RGB, one entry per point.
//
// The cloud owns its memory (std::vector); `colors` is either empty or has
// exactly points.size() entries. Which frame the points are in (camera,
// world, a reconstruction's normalised frame) is the caller's contract and is
// named by every function that produces or consumes a cloud.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace i2a::goal {

using Rgb8 = std::array<uint8_t, 3>;

struct PointCloud {
  std::vector<Eigen::Vector3d> points;
  std::vector<Rgb8> colors;  // empty, or one per point

  size_t size() const { return points.size(); }
  bool empty() const { return points.empty(); }
  bool has_colors() const { return !colors.empty() && colors.size() == points.size(); }
  void reserve(size_t n) {
    points.reserve(n);
    colors.reserve(n);
  }
  void push_back(const Eigen::Vector3d& p, const Rgb8& c) {
    points.push_back(p);
    colors.push_back(c);
  }
};

// Axis-aligned bounds of a non-empty point set.
struct Aabb {
  Eigen::Vector3d min = Eigen::Vector3d::Zero();
  Eigen::Vector3d max = Eigen::Vector3d::Zero();
  Eigen::Vector3d center() const { return 0.5 * (min + max); }
  Eigen::Vector3d extent() const { return max - min; }
};

Aabb compute_aabb(const std::vector<Eigen::Vector3d>& points);
Eigen::Vector3d compute_centroid(const std::vector<Eigen::Vector3d>& points);

// Keeps the points whose index is in `indices` (in that order).
PointCloud select(const PointCloud& cloud, const std::vector<size_t>& indices);

// Deterministic voxel-grid subsampling: one representative per occupied voxel
// of edge `voxel` (the point closest to the voxel centre, ties to the lower
// index), returned as indices into `points` in ascending order.
std::vector<size_t> voxel_subsample(const std::vector<Eigen::Vector3d>& points, double voxel);

// Every k-th index (0, k, 2k, ...) capped at `max_points` entries, used when
// a fixed budget matters more than uniform density.
std::vector<size_t> stride_subsample(size_t n, size_t max_points);

}  // namespace i2a::goal
