#include "targets/can/can_arm_kinematics.h"

#include "robot/arm_kinematics.h"
#include "targets/can/can_arm_model.h"

namespace i2a::can {

Eigen::Isometry3d origin_transform(const std::array<double, 3>& xyz, const std::array<double, 3>& rpy) {
  return robot::urdf_origin(xyz, rpy);
}

robot::LinkFrames can_forward_kinematics(const ArmConfig& config, const robot::JointVector& q) {
  return robot::chain_forward_kinematics(serial_chain(config), q);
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
