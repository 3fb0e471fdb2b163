// Kinematic model of a CAN arm from its config (robot::SerialChain,
// evaluated by robot/arm_kinematics.h; this is the config-side view): a serial chain of URDF-like
// joints (each joint frame = previous link * Trans(origin_xyz) *
// RPY(origin_rpy), then a rotation by q about `axis`), the base placed by
// base_xyz/base_rpy and the tool centre point by the gripper's
// tool_xyz/tool_rpy. Filled into robot::LinkFrames (link[0] the base,
// link[i] the frame after joint i, flange = hand = link[7], tcp), so code
// written for the Franka's frames reads a CAN arm's the same way; the
// collision volumes are the config's spheres per link. Fixed-size, no
// allocation (usable from the 1 kHz loop).
#pragma once

#include <array>
#include <cstddef>

#include <Eigen/Geometry>

#include "robot/franka_kinematics.h"
#include "robot/joint_types.h"
#include "targets/can/arm_config.h"

namespace i2a::can {

// URDF rpy: R = Rz(yaw) * Ry(pitch) * Rx(roll).
Eigen::Isometry3d origin_transform(const std::array<double, 3>& xyz, const std::array<double, 3>& rpy);

// config.joint_count must be robot::kArmDof.
robot::LinkFrames can_forward_kinematics(const ArmConfig& config, const robot::JointVector& q);

struct PosedSphere {
  Eigen::Vector3d center;  // base (world) frame
  double radius;
  size_t link;             // 1..7: the joint whose link carries it
};
inline constexpr size_t kMaxPosedSpheres = kMaxCanJoints * kMaxCollisionSpheres;

// The config's collision spheres at the pose `frames`; returns how many.
size_t posed_collision_spheres(const ArmConfig& config, const robot::LinkFrames& frames,
                               std::array<PosedSphere, kMaxPosedSpheres>* out);

}  // namespace i2a::can
