// NearestSearch: the nearest-neighbour interface ICP runs against, with an
// exact implementation (KdTree) and a coarse constant-time one
// (NearestGrid). Implementations are immutable after construction and safe
// to query from several threads.
#pragma once

#include <cstddef>
#include <vector>

#include <Eigen/Core>

namespace i2a::goal {

class NearestSearch {
 public:
  virtual ~NearestSearch() = default;
  virtual size_t size() const = 0;
  virtual const std::vector<Eigen::Vector3d>& points() const = 0;
  // Index and squared distance of the (approximately, for coarse searches)
  // nearest point; the set is non-empty.
  virtual void nearest(const Eigen::Vector3d& q, size_t* index, double* squared_distance) const = 0;
  // The nearest point if one lies strictly within sqrt(max_squared_distance);
  // false otherwise. Far queries are cheap this way: the search prunes at
  // the bound.
  virtual bool nearest_within(const Eigen::Vector3d& q, double max_squared_distance, size_t* index, double* squared_distance) const {
    nearest(q, index, squared_distance);
    return *squared_distance < max_squared_distance;
  }
};

// Index written for a query that has no point within the bound.
constexpr size_t kNoNeighbour = static_cast<size_t>(-1);

// Nearest-neighbour query for every point of `queries` (or of `subset` of
// them) moved by (R, t), split into `threads` contiguous ranges. Writes index
// and squared distance per query. With max_distance > 0, a query with no
// point that close gets index kNoNeighbour and distance +infinity.
// Bit-identical for any thread count.
void nearest_all(const NearestSearch& search, const std::vector<Eigen::Vector3d>& queries, const std::vector<size_t>* subset,
                 const Eigen::Matrix3d& R, const Eigen::Vector3d& t, int threads, std::vector<size_t>* index,
                 std::vector<double>* squared_distance, double max_distance = 0.0);

}  // namespace i2a::goal
