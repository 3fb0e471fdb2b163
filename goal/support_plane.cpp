#include "goal/support_plane.h"

#include <cmath>

#include <Eigen/Eigenvalues>

#include "goal/random.h"

namespace i2a::goal {

Result<PlaneFit> fit_support_plane(const ScenePoints& scene, const std::vector<uint8_t>* exclude, const PlaneFitOptions& options) {
  std::vector<Eigen::Vector3d> pts;
  size_t usable = 0;
  for (size_t i = 0; i < scene.valid.size(); ++i) usable += scene.valid[i] && !scene.far[i] && !(exclude && (*exclude)[i]);
  if (usable < 100) return Status::error("support plane: only " + std::to_string(usable) + " usable depth points");
  const size_t stride = std::max<size_t>(1, usable / std::max<size_t>(options.sample_points, 1));
  size_t seen = 0;
  for (size_t i = 0; i < scene.valid.size(); ++i) {
    if (!scene.valid[i] || scene.far[i] || (exclude && (*exclude)[i])) continue;
    if (seen++ % stride == 0) pts.push_back(scene.world[i]);
  }
  const double cos_tilt = std::cos(options.max_tilt_degrees * M_PI / 180.0);
  SplitMix64 rng(options.seed);
  PlaneFit best;
  for (int it = 0; it < options.iterations; ++it) {
    const Eigen::Vector3d& a = pts[rng.below(pts.size())];
    const Eigen::Vector3d& b = pts[rng.below(pts.size())];
    const Eigen::Vector3d& c = pts[rng.below(pts.size())];
    Eigen::Vector3d n = (b - a).cross(c - a);
    const double len = n.norm();
    if (!(len > 1e-9)) continue;
    n /= len;
    if (n.z() < 0.0) n = -n;
    if (n.z() < cos_tilt) continue;
    const double off = -n.dot(a);
    size_t count = 0;
    for (const Eigen::Vector3d& p : pts) count += std::abs(n.dot(p) + off) <= options.inlier_distance;
    if (count > best.inliers) {
      best.inliers = count;
      best.plane = Plane{n, off};
    }
  }
  if (best.inliers < 3) return Status::error("support plane: no near-horizontal plane found (is world +z up?)");
  // Least-squares refit on the inliers.
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> in;
  for (const Eigen::Vector3d& p : pts) {
    if (std::abs(best.plane.signed_distance(p)) <= options.inlier_distance) in.push_back(p);
  }
  for (const Eigen::Vector3d& p : in) mean += p;
  mean /= static_cast<double>(in.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& p : in) cov += (p - mean) * (p - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  Eigen::Vector3d n = es.eigenvectors().col(0);
  if (n.z() < 0.0) n = -n;
  best.plane = Plane{n, -n.dot(mean)};
  best.inliers = in.size();
  best.inlier_fraction = static_cast<double>(in.size()) / static_cast<double>(pts.size());
  return best;
}

}  // namespace i2a::goal
