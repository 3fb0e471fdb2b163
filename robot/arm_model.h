// ArmModel: everything the loop, the planner, the simulator and the
// collision check need to know about one 7-joint arm, provided by its
// target (targets/common/robot_target.h: RobotTarget::model()).
//
// - joint ranges, velocity bounds (constant per joint, or position
//   dependent like the FR3's: they fall to zero towards the stops),
//   acceleration and jerk limits. These are the nominal ones (the robot
//   controller's / simulator's); the planner and the rate limiter stay
//   limit_eps inside them (libfranka's kLimitEps) and, for a constant
//   velocity bound, lost_packet_ticks ticks at full acceleration inside it
//   (the Panda's libfranka 0.9 margin). motion/joint_limits.h computes both.
// - the kinematics: the Franka's DH table (robot/franka_kinematics.h) or a
//   URDF-like serial chain with collision spheres per link (a CAN arm's,
//   from its config); robot/arm_kinematics.h evaluates either.
// - the gripper's largest opening.
//
// Fixed size and trivially copyable: configs hold it by value and the
// 1 kHz loop reads it without allocating. The Panda and the FR3 are two
// constant instances (robot/franka_model.h: franka_arm()).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "robot/joint_types.h"

namespace i2a::robot {

inline constexpr size_t kArmNameCapacity = 48;  // bytes, NUL included
inline constexpr size_t kMaxLinkSpheres = 4;    // collision spheres per link of a chain

// A position-dependent velocity bound (libfranka 0.13's FR3 rule): at
// distance d from the stop it approaches, min(cap, max(0, sqrt(max(0,
// gain * d)) - offset)). The upper bound approaches upper_stop, the lower
// one (negated) lower_stop.
struct PositionVelocityRule {
  double cap = 0.0, offset = 0.0, gain = 0.0, upper_stop = 0.0, lower_stop = 0.0;
};

enum class VelocityRule : uint8_t { kConstant, kPositionDependent };
enum class ArmKinematics : uint8_t { kFranka, kSerialChain };

// One joint of a URDF-like chain: the joint frame is the previous link *
// Trans(origin_xyz) * RPY(origin_rpy), then a rotation by q about `axis`
// (a unit vector).
struct ChainJoint {
  std::array<double, 3> origin_xyz{}, origin_rpy{};
  std::array<double, 3> axis{0.0, 0.0, 1.0};
};

struct LinkSphere {
  std::array<double, 3> center{};  // m, in the link frame (after the joint)
  double radius = 0.0;
};

struct SerialChain {
  std::array<double, 3> base_xyz{}, base_rpy{};  // arm base in the frame the chain is given in
  std::array<ChainJoint, kArmDof> joints{};
  std::array<double, 3> tool_xyz{}, tool_rpy{};  // flange -> tool centre point
  // Collision volumes: spheres[i] ride on the link after joint i + 1.
  std::array<std::array<LinkSphere, kMaxLinkSpheres>, kArmDof> spheres{};
  std::array<size_t, kArmDof> sphere_count{};
};

struct ArmModel {
  std::array<char, kArmNameCapacity> name{};  // NUL-terminated ("panda", "fr3", a CAN arm's config name)
  JointVector lower{}, upper{};               // joint range, rad
  VelocityRule velocity_rule = VelocityRule::kConstant;
  JointVector max_velocity{};                 // rad/s, nominal (kConstant)
  std::array<PositionVelocityRule, kArmDof> position_velocity{};  // kPositionDependent
  JointVector max_acceleration{};             // rad/s^2, nominal
  JointVector max_jerk{};                     // rad/s^3, nominal
  double limit_eps = 0.0;                     // planner / rate limiter margin inside every nominal limit
  double lost_packet_ticks = 0.0;             // kConstant: velocity margin for this many ticks at full acceleration
  double max_gripper_opening = 0.0;           // m, both fingers
  ArmKinematics kinematics = ArmKinematics::kFranka;
  SerialChain chain{};                        // kSerialChain only

  const char* name_cstr() const noexcept { return name.data(); }
};

// Copies at most kArmNameCapacity - 1 characters of `text`.
constexpr std::array<char, kArmNameCapacity> arm_name(const char* text) {
  std::array<char, kArmNameCapacity> out{};
  for (size_t i = 0; i + 1 < kArmNameCapacity && text[i] != '\0'; ++i) out[i] = text[i];
  return out;
}

// True when every q_j lies in [lower_j, upper_j] (and is finite).
bool within_limits(const ArmModel& model, const JointVector& q) noexcept;

}  // namespace i2a::robot
