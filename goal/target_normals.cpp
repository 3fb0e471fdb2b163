#include "goal/target_normals.h"

#include <algorithm>

#include <Eigen/Eigenvalues>

#include "goal/parallel_for.h"

namespace i2a::goal {

void TargetNormals::ensure(const std::vector<size_t>& indices, int threads) {
  missing_.clear();
  for (size_t i : indices) {
    if (!done_[i]) {
      done_[i] = 1;  // claimed; filled below before anyone reads it
      missing_.push_back(i);
    }
  }
  const std::vector<Eigen::Vector3d>& pts = tree_.points();
  parallel_for(missing_.size(), threads, [&](size_t b, size_t e) {
    std::vector<size_t> nn;
    for (size_t m = b; m < e; ++m) {
      const size_t i = missing_[m];
      tree_.knn(pts[i], static_cast<size_t>(k_), &nn);
      Eigen::Vector3d c = Eigen::Vector3d::Zero();
      for (size_t j : nn) c += pts[j];
      c /= static_cast<double>(nn.size());
      Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
      for (size_t j : nn) cov += (pts[j] - c) * (pts[j] - c).transpose();
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
      normals_[i] = es.eigenvectors().col(0);
    }
  });
}

}  // namespace i2a::goal
