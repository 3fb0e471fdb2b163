#include "goal/kabsch.h"

#include <Eigen/LU>

#include <algorithm>
#include <numeric>
#include <string>

#include <Eigen/SVD>

#include "goal/point_cloud.h"
#include "goal/random.h"

namespace i2a::goal {

Result<RigidTransform> kabsch(const std::vector<Eigen::Vector3d>& src, const std::vector<Eigen::Vector3d>& dst,
                              const std::vector<double>* weights) {
  if (src.size() != dst.size()) {
    return Status::error("kabsch: " + std::to_string(src.size()) + " source points but " + std::to_string(dst.size()) + " target points");
  }
  if (weights && weights->size() != src.size()) return Status::error("kabsch: weight count does not match point count");
  if (src.size() < 3) return Status::error("kabsch: need at least 3 correspondences, got " + std::to_string(src.size()));
  double wsum = 0.0;
  Eigen::Vector3d cs = Eigen::Vector3d::Zero(), cd = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < src.size(); ++i) {
    const double w = weights ? (*weights)[i] : 1.0;
    if (!(w >= 0.0)) return Status::error("kabsch: negative or NaN weight at correspondence " + std::to_string(i));
    wsum += w;
    cs += w * src[i];
    cd += w * dst[i];
  }
  if (!(wsum > 0.0)) return Status::error("kabsch: total weight is zero");
  cs /= wsum;
  cd /= wsum;
  Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < src.size(); ++i) {
    const double w = weights ? (*weights)[i] : 1.0;
    h += w * (src[i] - cs) * (dst[i] - cd).transpose();
  }
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d sv = svd.singularValues();
  // With one non-zero singular value the points are collinear and the
  // rotation about that line is free; refuse rather than pick one.
  if (!(sv(0) > 0.0) || sv(1) <= 1e-12 * sv(0)) {
    return Status::error("kabsch: degenerate configuration (points collinear or coincident), rotation undetermined");
  }
  const Eigen::Matrix3d u = svd.matrixU(), v = svd.matrixV();
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (v * u.transpose()).determinant() < 0.0 ? -1.0 : 1.0;
  RigidTransform out;
  out.R = v * d * u.transpose();
  out.t = cd - out.R * cs;
  return out;
}

Result<RigidTransform> release_random_pair_kabsch(const std::vector<Eigen::Vector3d>& src,
                                                  const std::vector<Eigen::Vector3d>& dst, uint64_t seed) {
  const size_t n = std::min(src.size(), dst.size());
  if (n < 3) return Status::error("release kabsch: need at least 3 points in each set");
  std::vector<Eigen::Vector3d> a = src, b = dst;
  if (src.size() != dst.size()) {
    SplitMix64 rng(seed);
    const auto draw = [&rng, n](const std::vector<Eigen::Vector3d>& from) {
      std::vector<size_t> idx(from.size());
      std::iota(idx.begin(), idx.end(), size_t{0});
      for (size_t i = 0; i < n; ++i) std::swap(idx[i], idx[i + rng.below(idx.size() - i)]);
      std::vector<Eigen::Vector3d> out(n);
      for (size_t i = 0; i < n; ++i) out[i] = from[idx[i]];
      return out;
    };
    a = draw(src);
    b = draw(dst);
  }
  const Eigen::Vector3d c = compute_centroid(a);
  Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
  Eigen::Vector3d mean_dst = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < n; ++i) {
    h += (a[i] - c) * (b[i] - c).transpose();
    mean_dst += b[i];
  }
  mean_dst /= static_cast<double>(n);
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d vt = svd.matrixV().transpose();
  Eigen::Matrix3d r = vt.transpose() * svd.matrixU().transpose();
  if (r.determinant() < 0.0) {
    vt.row(2) *= -1.0;
    r = vt.transpose() * svd.matrixU().transpose();
  }
  RigidTransform out;
  out.R = r;
  // mean(dst_centered - R src_centered) with src_centered of zero mean.
  out.t = mean_dst - c;
  return out;
}

}  // namespace i2a::goal
