// RigidTransform: x' = R x + t (R proper rotation, t in metres), plus the
// conversions between the two conventions this stage meets:
//
//   * origin convention  - R and t act about the frame's origin (what ICP,
//     Kabsch and a 4x4 pose file give);
//   * centroid convention - the one the Imagine2Act policy was trained with
//     for T_obj: R rotates about the object's initial centroid c and t is the
//     displacement of that centroid, x' = R (x - c) + c + t.
//
// Both describe the same motion; t_centroid = R c + t_origin - c.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace i2a::goal {

struct RigidTransform {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();

  Eigen::Vector3d apply(const Eigen::Vector3d& x) const { return R * x + t; }
  RigidTransform inverse() const { return {R.transpose(), -(R.transpose() * t)}; }
  // (a * b)(x) = a(b(x))
  RigidTransform operator*(const RigidTransform& b) const { return {R * b.R, R * b.t + t}; }
  Eigen::Matrix4d matrix() const {
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    m.topLeftCorner<3, 3>() = R;
    m.topRightCorner<3, 1>() = t;
    return m;
  }
  static RigidTransform from_matrix(const Eigen::Matrix4d& m) {
    return {m.topLeftCorner<3, 3>(), m.topRightCorner<3, 1>()};
  }
};

// Geodesic angle between two rotations, radians in [0, pi]:
// arccos((tr(A^T B) - 1) / 2), evaluated as atan2(sin, cos) for accuracy
// near 0.
double rotation_angle_between(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b);
inline double rotation_angle(const Eigen::Matrix3d& r) { return rotation_angle_between(Eigen::Matrix3d::Identity(), r); }

// Origin convention -> centroid convention about `centroid` (and back).
RigidTransform to_centroid_convention(const RigidTransform& origin, const Eigen::Vector3d& centroid);
RigidTransform to_origin_convention(const RigidTransform& centroid_form, const Eigen::Vector3d& centroid);

// Nearest rotation (SVD projection onto SO(3)), used after accumulating
// floating-point products so that R stays orthonormal.
Eigen::Matrix3d orthonormalize(const Eigen::Matrix3d& m);

// Rotation of `angle` radians about the unit `axis`.
Eigen::Matrix3d axis_angle(const Eigen::Vector3d& axis, double angle);

}  // namespace i2a::goal
