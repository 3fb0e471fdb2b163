#include "targets/can/can_arm_model.h"

#include <string>

namespace i2a::can {
namespace {
// libfranka's kLimitEps, the same margin the Franka's planner keeps.
constexpr double kLimitEps = 1e-3;
}  // namespace

robot::SerialChain serial_chain(const ArmConfig& config) {
  robot::SerialChain chain;
  chain.base_xyz = config.base_xyz;
  chain.base_rpy = config.base_rpy;
  for (size_t i = 0; i < static_cast<size_t>(robot::kArmDof) && i < config.joint_count; ++i) {
    const JointConfig& j = config.joints[i];
    chain.joints[i] = robot::ChainJoint{j.origin_xyz, j.origin_rpy, j.axis};
    chain.sphere_count[i] = j.sphere_count;
    for (size_t s = 0; s < j.sphere_count; ++s) chain.spheres[i][s] = robot::LinkSphere{j.spheres[s].center, j.spheres[s].radius};
  }
  chain.tool_xyz = config.gripper.tool_xyz;
  chain.tool_rpy = config.gripper.tool_rpy;
  return chain;
}

Result<robot::ArmModel> arm_model_from_config(const ArmConfig& config) {
  const std::string name = "CAN arm '" + config.name + "': ";
  if (config.joint_count != static_cast<size_t>(robot::kArmDof)) {
    return Status::error(name + "the arm model has " + std::to_string(robot::kArmDof) + " joints, the config " +
                         std::to_string(config.joint_count));
  }
  if (config.name.size() >= robot::kArmNameCapacity) {
    return Status::error(name + "name longer than " + std::to_string(robot::kArmNameCapacity - 1) + " characters");
  }
  robot::ArmModel m{};
  m.name = robot::arm_name(config.name.c_str());
  for (size_t i = 0; i < static_cast<size_t>(robot::kArmDof); ++i) {
    const MotorConfig& motor = config.joints[i].motor;
    m.lower[i] = motor.min_rad;
    m.upper[i] = motor.max_rad;
    m.max_velocity[i] = motor.max_velocity;
    m.max_acceleration[i] = motor.max_acceleration;
    m.max_jerk[i] = motor.max_jerk;
    if (!(motor.max_velocity > kLimitEps && motor.max_acceleration > kLimitEps && motor.max_jerk > kLimitEps)) {
      return Status::error(name + "joint " + std::to_string(i + 1) + ": max_velocity, max_acceleration and max_jerk must exceed " +
                           std::to_string(kLimitEps));
    }
  }
  m.velocity_rule = robot::VelocityRule::kConstant;
  m.limit_eps = kLimitEps;
  m.lost_packet_ticks = 0.0;
  m.max_gripper_opening = config.gripper.present ? config.gripper.max_width_m : 0.0;
  m.kinematics = robot::ArmKinematics::kSerialChain;
  m.chain = serial_chain(config);
  return m;
}

}  // namespace i2a::can
