#include "goal/target_normals.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>

#include "goal/parallel_for.h"
#include "goal/point_cloud.h"

namespace i2a::goal {
namespace {

constexpr uint8_t kFree = 0, kWriting = 1, kPublished = 2;

// The grid's cell: 1.5x the median distance to the k-th neighbour over a
// strided sample, so that most points find their k neighbours within a
// cell (the others go to the tree); the 3x3x3 block then holds about
// 6-10 k points on a surface.
double neighbourhood_cell(const KdTree& tree, size_t k) {
  const std::vector<Eigen::Vector3d>& pts = tree.points();
  std::vector<size_t> nn;
  std::vector<double> kth;
  for (size_t i : stride_subsample(pts.size(), 128)) {
    if (!pts[i].allFinite()) continue;
    tree.knn(pts[i], k, &nn);
    kth.push_back((pts[nn.back()] - pts[i]).norm());
  }
  if (kth.empty()) return 0.0;
  std::nth_element(kth.begin(), kth.begin() + static_cast<std::ptrdiff_t>(kth.size() / 2), kth.end());
  return 1.5 * kth[kth.size() / 2];
}

}  // namespace

TargetNormals::TargetNormals(const KdTree& tree, int k, double min_radius)
    : tree_(tree), k_(k), min_radius_(min_radius), normals_(tree.size()), centres_(tree.size()), state_(new std::atomic<uint8_t>[tree.size()]()) {
  // Below a few thousand points the tree is as fast and the grid not worth building.
  const size_t kk = std::min<size_t>(static_cast<size_t>(std::max(k_, 1)), 32);
  if (tree.size() >= 4096) {
    const double cell = neighbourhood_cell(tree, kk);
    if (cell > 0.0 && std::isfinite(cell)) grid_ = std::make_unique<RadiusGrid>(tree.points(), cell);
  }
}

Eigen::Vector3d TargetNormals::compute(size_t i, std::vector<std::pair<double, uint32_t>>* scratch, std::vector<size_t>* nn,
                                       Eigen::Vector3d* centre) const {
  const std::vector<Eigen::Vector3d>& pts = tree_.points();
  const size_t k = std::min<size_t>(static_cast<size_t>(std::max(k_, 1)), std::min<size_t>(32, pts.size()));
  if (grid_ == nullptr || !grid_->nearest_k(pts[i], k, scratch, nn)) tree_.knn(pts[i], k, nn);
  bool metric = false;
  if (min_radius_ > 0.0 && !nn->empty() && (pts[nn->back()] - pts[i]).norm() < min_radius_) {
    std::vector<std::pair<size_t, double>> within;
    tree_.radius(pts[i], min_radius_, &within);
    nn->clear();
    for (const auto& w : within) nn->push_back(w.first);
    metric = true;
  }
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (size_t j : *nn) c += pts[j];
  c /= static_cast<double>(nn->size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (size_t j : *nn) cov += (pts[j] - c) * (pts[j] - c).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  // The plane's anchor: the neighbourhood's centroid where that is the
  // small metric one (its offset from a curved surface, r^2 / 4R, is a
  // fraction of the noise it averages out); elsewhere the point itself
  // (32 neighbours of a sparse cloud span centimetres, and their centroid
  // lies off any curved surface or edge).
  *centre = metric ? c : pts[i];
  return es.eigenvectors().col(0);
}

void TargetNormals::lookup(const std::vector<size_t>& indices, int threads, std::vector<Eigen::Vector3d>* out, std::vector<Eigen::Vector3d>* centres) {
  out->resize(indices.size());
  if (centres != nullptr) centres->resize(indices.size());
  // (index, position) of every request not published yet, sorted so that
  // each missing index is computed once per call.
  std::vector<std::pair<size_t, size_t>> missing;
  for (size_t j = 0; j < indices.size(); ++j) {
    const size_t i = indices[j];
    if (state_[i].load(std::memory_order_acquire) == kPublished) {
      (*out)[j] = normals_[i];
      if (centres != nullptr) (*centres)[j] = centres_[i];
    } else {
      missing.emplace_back(i, j);
    }
  }
  if (missing.empty()) return;
  std::sort(missing.begin(), missing.end());
  std::vector<size_t> first;  // positions in `missing` where a new index starts
  for (size_t m = 0; m < missing.size(); ++m) {
    if (m == 0 || missing[m].first != missing[m - 1].first) first.push_back(m);
  }
  first.push_back(missing.size());
  computed_.fetch_add(first.size() - 1, std::memory_order_relaxed);
  parallel_for(first.size() - 1, threads, [&](size_t b, size_t e) {
    std::vector<std::pair<double, uint32_t>> scratch;
    std::vector<size_t> nn;
    for (size_t u = b; u < e; ++u) {
      const size_t i = missing[first[u]].first;
      Eigen::Vector3d centre;
      const Eigen::Vector3d n = compute(i, &scratch, &nn, &centre);
      for (size_t m = first[u]; m < first[u + 1]; ++m) {
        (*out)[missing[m].second] = n;
        if (centres != nullptr) (*centres)[missing[m].second] = centre;
      }
      uint8_t expected = kFree;
      if (state_[i].compare_exchange_strong(expected, kWriting, std::memory_order_acq_rel)) {
        normals_[i] = n;
        centres_[i] = centre;
        state_[i].store(kPublished, std::memory_order_release);
      }
    }
  });
}

}  // namespace i2a::goal
