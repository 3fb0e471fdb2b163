#include "goal/reconstruction_scale.h"

#include <algorithm>
#include <limits>

#include "goal/point_cloud.h"
#include "goal/registration.h"

namespace i2a::goal {

Eigen::Vector3d oriented_box_extent(const std::vector<Eigen::Vector3d>& points) {
  const PrincipalAxes pa = principal_axes(points);
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  for (const Eigen::Vector3d& p : points) {
    const Eigen::Vector3d q = pa.axes.transpose() * (p - pa.centroid);
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  return points.empty() ? Eigen::Vector3d::Zero() : Eigen::Vector3d(hi - lo);
}

double release_scale(const std::vector<Eigen::Vector3d>& anchor_points, const std::vector<Eigen::Vector3d>& cloud_points, double scale2) {
  const Eigen::Vector3d a = oriented_box_extent(anchor_points);
  const Eigen::Vector3d c = compute_aabb(cloud_points).extent();
  double r = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i) r = std::min(r, a(i) / (c(i) + 1e-8));
  return r * scale2;
}

}  // namespace i2a::goal
