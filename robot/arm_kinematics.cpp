#include "robot/arm_kinematics.h"

namespace i2a::robot {

Eigen::Isometry3d urdf_origin(const std::array<double, 3>& xyz, const std::array<double, 3>& rpy) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(xyz[0], xyz[1], xyz[2]);
  t.linear() = (Eigen::AngleAxisd(rpy[2], Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(rpy[1], Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(rpy[0], Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  return t;
}

LinkFrames chain_forward_kinematics(const SerialChain& chain, const JointVector& q, const Eigen::Isometry3d& base) {
  LinkFrames f;
  f.link[0] = base * urdf_origin(chain.base_xyz, chain.base_rpy);
  for (size_t i = 0; i < static_cast<size_t>(kArmDof); ++i) {
    const ChainJoint& j = chain.joints[i];
    Eigen::Isometry3d rotation = Eigen::Isometry3d::Identity();
    rotation.linear() = Eigen::AngleAxisd(q[i], Eigen::Vector3d(j.axis[0], j.axis[1], j.axis[2])).toRotationMatrix();
    f.link[i + 1] = f.link[i] * urdf_origin(j.origin_xyz, j.origin_rpy) * rotation;
  }
  f.flange = f.link[kArmDof];
  f.hand = f.flange;
  f.tcp = f.flange * urdf_origin(chain.tool_xyz, chain.tool_rpy);
  return f;
}

LinkFrames arm_forward_kinematics(const ArmModel& model, const JointVector& q, const Eigen::Isometry3d& base) {
  if (model.kinematics == ArmKinematics::kSerialChain) return chain_forward_kinematics(model.chain, q, base);
  return forward_kinematics(q, base);
}

Eigen::Isometry3d arm_tcp_pose(const ArmModel& model, const JointVector& q) {
  return arm_forward_kinematics(model, q).tcp;
}

Jacobian arm_point_jacobian(const ArmModel& model, const LinkFrames& frames, const Eigen::Vector3d& point,
                            int joints) {
  if (model.kinematics != ArmKinematics::kSerialChain) return point_jacobian(frames, point, joints);
  Jacobian jac = Jacobian::Zero();
  for (int i = 0; i < joints && i < kArmDof; ++i) {
    const Eigen::Isometry3d& joint_frame = frames.link[static_cast<size_t>(i) + 1];
    const std::array<double, 3>& a = model.chain.joints[static_cast<size_t>(i)].axis;
    // The rotation about `axis` leaves it fixed: it is the same in the frame after the joint.
    const Eigen::Vector3d axis = joint_frame.linear() * Eigen::Vector3d(a[0], a[1], a[2]);
    jac.block<3, 1>(0, i) = axis.cross(point - joint_frame.translation());
    jac.block<3, 1>(3, i) = axis;
  }
  return jac;
}

}  // namespace i2a::robot
