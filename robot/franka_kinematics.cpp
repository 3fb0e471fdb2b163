#include "robot/franka_kinematics.h"

#include <cmath>

#include "robot/franka_model.h"

namespace i2a::robot {

Eigen::Isometry3d dh_transform(double a, double d, double alpha, double theta) {
  const double ca = std::cos(alpha), sa = std::sin(alpha);
  const double ct = std::cos(theta), st = std::sin(theta);
  // Rot_x(alpha) * Trans_x(a) * Rot_z(theta) * Trans_z(d), written out.
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  Eigen::Matrix3d r;
  r << ct, -st, 0.0,
       st * ca, ct * ca, -sa,
       st * sa, ct * sa, ca;
  t.linear() = r;
  t.translation() = Eigen::Vector3d(a, -sa * d, ca * d);
  return t;
}

LinkFrames forward_kinematics(const JointVector& q, const Eigen::Isometry3d& base) {
  LinkFrames f;
  f.link[0] = base;
  for (int i = 0; i < kArmDof; ++i) {
    const DhRow& row = kFrankaDh[i];
    f.link[i + 1] = f.link[i] * dh_transform(row.a, row.d, row.alpha, q[i]);
  }
  f.flange = f.link[kArmDof] * Eigen::Translation3d(0.0, 0.0, kFlangeD);
  f.hand = f.flange * Eigen::AngleAxisd(kHandYaw, Eigen::Vector3d::UnitZ());
  f.tcp = f.hand * Eigen::Translation3d(0.0, 0.0, kTcpOffset);
  return f;
}

Eigen::Isometry3d tcp_pose(RobotModel /*model*/, const JointVector& q) {
  return forward_kinematics(q).tcp;
}

Jacobian point_jacobian(const LinkFrames& frames, const Eigen::Vector3d& point, int joints) {
  Jacobian j = Jacobian::Zero();
  for (int i = 0; i < joints && i < kArmDof; ++i) {
    const Eigen::Isometry3d& joint_frame = frames.link[i + 1];
    const Eigen::Vector3d axis = joint_frame.linear().col(2);
    j.block<3, 1>(0, i) = axis.cross(point - joint_frame.translation());
    j.block<3, 1>(3, i) = axis;
  }
  return j;
}

Jacobian tcp_jacobian(const JointVector& q) {
  const LinkFrames frames = forward_kinematics(q);
  return point_jacobian(frames, frames.tcp.translation());
}

}  // namespace i2a::robot
