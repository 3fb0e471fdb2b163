// The robot::ArmModel of a CAN arm, from its config: joint ranges
// (min_rad/max_rad), constant velocity bounds (max_velocity), acceleration
// and jerk limits (max_acceleration, max_jerk), the URDF-like chain with its
// collision spheres, the tool transform and the gripper's max_width_m.
// The planner and the rate limiter stay motion::kLimitEps inside these,
// with no lost-packet margin (the target checks the nominal velocity).
#pragma once

#include "common/status.h"
#include "robot/arm_model.h"
#include "targets/can/arm_config.h"

namespace i2a::can {

// Needs joint_count == robot::kArmDof and a name that fits robot::kArmNameCapacity.
Result<robot::ArmModel> arm_model_from_config(const ArmConfig& config);

// The config's kinematic chain (base, joints, tool, spheres); the config
// must have robot::kArmDof joints.
robot::SerialChain serial_chain(const ArmConfig& config);

}  // namespace i2a::can
