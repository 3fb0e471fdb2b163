#include "goal/trimmed_icp.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <utility>

#include <Eigen/Cholesky>

#include "goal/kabsch.h"
#include "goal/target_normals.h"

namespace i2a::goal {
namespace {

// One Gauss-Newton step of point-to-plane ICP (small-angle linearisation):
// minimises sum ((p + w x p + d - q) . n)^2 over (w, d) for the current moved
// source points p, then composes the step with `current`.
bool point_to_plane_step(const std::vector<Eigen::Vector3d>& moved, const std::vector<Eigen::Vector3d>& dst,
                         const std::vector<Eigen::Vector3d>& normals, const RigidTransform& current, RigidTransform* next) {
  Eigen::Matrix<double, 6, 6> ata = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> atb = Eigen::Matrix<double, 6, 1>::Zero();
  for (size_t i = 0; i < moved.size(); ++i) {
    Eigen::Matrix<double, 6, 1> a;
    a.head<3>() = moved[i].cross(normals[i]);
    a.tail<3>() = normals[i];
    const double b = (dst[i] - moved[i]).dot(normals[i]);
    ata.noalias() += a * a.transpose();
    atb.noalias() += a * b;
  }
  const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(ata);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) return false;
  const Eigen::Matrix<double, 6, 1> x = ldlt.solve(atb);
  if (!x.allFinite()) return false;
  // A rank-deficient system (a plane, a cylinder) leaves some directions
  // free; LDLT then returns a huge step there, which is refused.
  if (x.head<3>().norm() > 0.5 || x.tail<3>().norm() > 1e3) return false;
  const double angle = x.head<3>().norm();
  const Eigen::Matrix3d dr = angle > 0.0 ? axis_angle(x.head<3>() / angle, angle) : Eigen::Matrix3d::Identity();
  const RigidTransform delta{dr, x.tail<3>()};
  *next = delta * current;
  next->R = orthonormalize(next->R);
  return true;
}

}  // namespace

IcpResult trimmed_icp(const std::vector<Eigen::Vector3d>& source, const std::vector<size_t>* subset, const NearestSearch& target,
                      const RigidTransform& initial, const IcpOptions& options) {
  IcpResult res;
  res.transform = initial;
  const size_t n = subset ? subset->size() : source.size();
  if (n < 3 || target.size() == 0) return res;
  std::vector<size_t> nn_index;
  std::vector<double> nn_d2;
  std::vector<std::pair<double, size_t>> order(n);
  std::vector<Eigen::Vector3d> src, dst, nrm, centres;
  std::vector<size_t> matched;
  src.reserve(n);
  dst.reserve(n);
  // Fractional-ICP denominators (k/n)^lambda, computed once per call.
  std::vector<double> denom;
  if (options.fixed_fraction <= 0.0) {
    denom.resize(n + 1);
    for (size_t k = 0; k <= n; ++k) denom[k] = std::pow(static_cast<double>(k) / static_cast<double>(n), options.lambda);
  }
  const double cap2 = options.max_distance > 0.0 ? options.max_distance * options.max_distance : std::numeric_limits<double>::infinity();
  const double bound = options.max_distance > 0.0 ? options.max_distance : options.search_bound;
  for (int it = 0; it < options.max_iterations; ++it) {
    nearest_all(target, source, subset, res.transform.R, res.transform.t, options.threads, &nn_index, &nn_d2, bound);
    // (distance, index) pairs sort by distance and break ties by index;
    // pairs beyond the cap (or without a neighbour within the bound) are
    // never used, so only the usable ones are sorted.
    size_t usable = 0;
    for (size_t i = 0; i < n; ++i) {
      if (nn_d2[i] <= cap2 && std::isfinite(nn_d2[i])) order[usable++] = {nn_d2[i], i};
    }
    std::sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(usable));
    if (usable < 3) break;
    size_t k = usable;
    if (options.fixed_fraction > 0.0) {
      k = std::min(usable, std::max<size_t>(3, static_cast<size_t>(std::lround(options.fixed_fraction * static_cast<double>(n)))));
    } else {
      const size_t kmin = std::min(usable, std::max<size_t>(3, static_cast<size_t>(std::ceil(options.min_fraction * static_cast<double>(n)))));
      double sum = 0.0, best = std::numeric_limits<double>::infinity();
      for (size_t j = 0; j < usable; ++j) {
        sum += order[j].first;
        const size_t kk = j + 1;
        if (kk < kmin) continue;
        const double obj = std::sqrt(sum / static_cast<double>(kk)) / denom[kk];
        if (obj < best) {
          best = obj;
          k = kk;
        }
      }
    }
    src.clear();
    dst.clear();
    double sum = 0.0;
    for (size_t j = 0; j < k; ++j) {
      const size_t i = order[j].second;
      src.push_back(source[subset ? (*subset)[i] : i]);
      dst.push_back(target.points()[nn_index[i]]);
      sum += order[j].first;
    }
    res.rmse = std::sqrt(sum / static_cast<double>(k));
    res.kept_fraction = static_cast<double>(k) / static_cast<double>(n);
    res.iterations = it + 1;
    RigidTransform next;
    bool stepped = false;
    if (options.normals != nullptr) {
      matched.clear();
      for (size_t j = 0; j < k; ++j) matched.push_back(nn_index[order[j].second]);
      options.normals->lookup(matched, options.threads, &nrm, options.plane_centres ? &centres : nullptr);
      if (options.plane_centres) dst.swap(centres);
      for (size_t j = 0; j < k; ++j) src[j] = res.transform.apply(src[j]);
      stepped = point_to_plane_step(src, dst, nrm, res.transform, &next);
      if (!stepped) {
        // Fall back to a Kabsch step on the original source points.
        for (size_t j = 0; j < k; ++j) src[j] = source[subset ? (*subset)[order[j].second] : order[j].second];
      }
    }
    if (!stepped) {
      Result<RigidTransform> step = kabsch(src, dst);
      if (!step.is_ok()) break;
      next = step.value();
    }
    const RigidTransform delta = next * res.transform.inverse();
    res.transform = next;
    if (rotation_angle(delta.R) < options.stop_rotation && delta.t.norm() < options.stop_translation) {
      res.converged = true;
      break;
    }
  }
  return res;
}

}  // namespace i2a::goal
