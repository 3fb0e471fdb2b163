#include "goal/kd_tree.h"

#include <algorithm>
#include <cmath>
#include <limits>

// GCC 12 reports a false "potential null pointer dereference" inside
// std::vector::resize when inlined from nanoflann's buildIndex(); the
// warning is suppressed for this translation unit only.
#pragma GCC diagnostic ignored "-Wnull-dereference"
#include <nanoflann.hpp>


namespace i2a::goal {
namespace {

struct Adaptor {
  const std::vector<Eigen::Vector3d>* pts;
  size_t kdtree_get_point_count() const { return pts->size(); }
  double kdtree_get_pt(size_t i, size_t dim) const { return (*pts)[i][static_cast<Eigen::Index>(dim)]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const { return false; }
};

// One-nearest result set that starts with a bound, so that nanoflann prunes
// every branch farther than it (KNNResultSet starts unbounded).
struct BoundedNearest {
  double best;
  size_t index = static_cast<size_t>(-1);
  explicit BoundedNearest(double bound2) : best(bound2) {}
  bool full() const { return true; }
  double worstDist() const { return best; }
  bool addPoint(double d2, size_t i) {
    // nanoflann reads worstDist() once per leaf, so within a leaf it may
    // offer a point farther than one it offered just before: keep the best.
    if (d2 < best) {
      best = d2;
      index = i;
    }
    return true;
  }
};

using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, Adaptor>, Adaptor, 3, size_t>;

}  // namespace

struct KdTree::Impl {
  Adaptor adaptor;
  Tree tree;
  explicit Impl(const std::vector<Eigen::Vector3d>& p)
      : adaptor{&p}, tree(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(12)) {
    tree.buildIndex();
  }
};

KdTree::KdTree(const std::vector<Eigen::Vector3d>& points) : impl_(std::make_unique<Impl>(points)) {}
KdTree::~KdTree() = default;

size_t KdTree::size() const { return impl_->adaptor.pts->size(); }
const std::vector<Eigen::Vector3d>& KdTree::points() const { return *impl_->adaptor.pts; }

void KdTree::nearest(const Eigen::Vector3d& q, size_t* index, double* squared_distance) const {
  nanoflann::KNNResultSet<double, size_t> result(1);
  size_t idx = 0;
  double d2 = 0.0;
  result.init(&idx, &d2);
  impl_->tree.findNeighbors(result, q.data(), nanoflann::SearchParams(32, 0.0f, false));
  *index = idx;
  *squared_distance = d2;
}

bool KdTree::nearest_within(const Eigen::Vector3d& q, double max_squared_distance, size_t* index, double* squared_distance) const {
  BoundedNearest result(max_squared_distance);
  impl_->tree.findNeighbors(result, q.data(), nanoflann::SearchParams(32, 0.0f, false));
  if (result.index == static_cast<size_t>(-1)) return false;
  *index = result.index;
  *squared_distance = result.best;
  return true;
}

double KdTree::kth_distance(const Eigen::Vector3d& q, size_t k) const {
  k = std::max<size_t>(1, std::min(k, size()));
  size_t idx[16];
  double d2[16];
  k = std::min<size_t>(k, 16);
  nanoflann::KNNResultSet<double, size_t> result(k);
  result.init(idx, d2);
  impl_->tree.findNeighbors(result, q.data(), nanoflann::SearchParams(32, 0.0f, false));
  return std::sqrt(d2[result.size() - 1]);
}

void KdTree::knn(const Eigen::Vector3d& q, size_t k, std::vector<size_t>* out) const {
  k = std::min<size_t>(std::max<size_t>(k, 1), std::min<size_t>(32, size()));
  size_t idx[32];
  double d2[32];
  nanoflann::KNNResultSet<double, size_t> result(k);
  result.init(idx, d2);
  impl_->tree.findNeighbors(result, q.data(), nanoflann::SearchParams(32, 0.0f, true));
  out->assign(idx, idx + result.size());
}

void KdTree::radius(const Eigen::Vector3d& q, double r, std::vector<std::pair<size_t, double>>* out) const {
  out->clear();
  nanoflann::SearchParams params(32, 0.0f, false);
  // nanoflann keeps points strictly inside; the next double up makes the
  // bound inclusive, as documented.
  impl_->tree.radiusSearch(q.data(), std::nextafter(r * r, std::numeric_limits<double>::infinity()), *out, params);
  std::sort(out->begin(), out->end());
}

}  // namespace i2a::goal
