#include "targets/can/can_arm_kinematics.h"

namespace i2a::can {

Eigen::Isometry3d origin_transform(const std::array<double, 3>& xyz, const std::array<double, 3>& rpy) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(xyz[0], xyz[1], xyz[2]);
  t.linear() = (Eigen::AngleAxisd(rpy[2], Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(rpy[1], Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(rpy[0], Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  return t;
}

robot::LinkFrames can_forward_kinematics(const ArmConfig& config, const robot::JointVector& q) {
  robot::LinkFrames f;
  f.link[0] = origin_transform(config.base_xyz, config.base_rpy);
  for (size_t i = 0; i < static_cast<size_t>(robot::kArmDof); ++i) {
    const JointConfig& j = config.joints[i];
    Eigen::Isometry3d rotation = Eigen::Isometry3d::Identity();
    rotation.linear() = Eigen::AngleAxisd(q[i], Eigen::Vector3d(j.axis[0], j.axis[1], j.axis[2])).toRotationMatrix();
    f.link[i + 1] = f.link[i] * origin_transform(j.origin_xyz, j.origin_rpy) * rotation;
  }
  f.flange = f.link[robot::kArmDof];
  f.hand = f.flange;
  f.tcp = f.flange * origin_transform(config.gripper.tool_xyz, config.gripper.tool_rpy);
  return f;
}

size_t posed_collision_spheres(const ArmConfig& config, const robot::LinkFrames& frames,
                               std::array<PosedSphere, kMaxPosedSpheres>* out) {
  size_t n = 0;
  for (size_t i = 0; i < config.joint_count && i < static_cast<size_t>(robot::kArmDof); ++i) {
    const JointConfig& j = config.joints[i];
    for (size_t s = 0; s < j.sphere_count; ++s) {
      const CollisionSphere& c = j.spheres[s];
      (*out)[n++] = PosedSphere{frames.link[i + 1] * Eigen::Vector3d(c.center[0], c.center[1], c.center[2]), c.radius, i + 1};
    }
  }
  return n;
}

}  // namespace i2a::can
