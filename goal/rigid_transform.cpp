#include "goal/rigid_transform.h"

#include <Eigen/LU>

#include <algorithm>
#include <cmath>

#include <Eigen/SVD>

namespace i2a::goal {

double rotation_angle_between(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  // atan2(sin, cos) rather than acos(cos): the same angle, but acos loses
  // half the digits near 0, where agreement is judged.
  const Eigen::Matrix3d m = a.transpose() * b;
  const double c = (m.trace() - 1.0) / 2.0;
  const double s = 0.5 * Eigen::Vector3d(m(2, 1) - m(1, 2), m(0, 2) - m(2, 0), m(1, 0) - m(0, 1)).norm();
  return std::atan2(s, std::clamp(c, -1.0, 1.0));
}

RigidTransform to_centroid_convention(const RigidTransform& origin, const Eigen::Vector3d& centroid) {
  return {origin.R, origin.R * centroid + origin.t - centroid};
}

RigidTransform to_origin_convention(const RigidTransform& centroid_form, const Eigen::Vector3d& centroid) {
  return {centroid_form.R, centroid_form.t + centroid - centroid_form.R * centroid};
}

Eigen::Matrix3d orthonormalize(const Eigen::Matrix3d& m) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d u = svd.matrixU();
  const Eigen::Matrix3d v = svd.matrixV();
  if ((u * v.transpose()).determinant() < 0.0) u.col(2) = -u.col(2);
  return u * v.transpose();
}

Eigen::Matrix3d axis_angle(const Eigen::Vector3d& axis, double angle) {
  return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
}

}  // namespace i2a::goal
