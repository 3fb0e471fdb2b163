#include "targets/common/robot_target.h"

namespace i2a::targets {

const char* target_error_name(TargetError error) noexcept {
  switch (error) {
    case TargetError::kNone: return "none";
    case TargetError::kJointMotionGeneratorVelocityLimitsViolation:
      return "joint_motion_generator_velocity_limits_violation";
    case TargetError::kJointMotionGeneratorVelocityDiscontinuity:
      return "joint_motion_generator_velocity_discontinuity";
    case TargetError::kJointMotionGeneratorAccelerationDiscontinuity:
      return "joint_motion_generator_acceleration_discontinuity";
    case TargetError::kJointMotionGeneratorPositionLimitsViolation:
      return "joint_motion_generator_position_limits_violation";
    case TargetError::kJointPositionMotionGeneratorStartPoseInvalid:
      return "joint_position_motion_generator_start_pose_invalid";
    case TargetError::kCommunicationConstraintsViolation: return "communication_constraints_violation";
    case TargetError::kNonFiniteCommand: return "non_finite_command";
    case TargetError::kNetworkError: return "network_error";
    case TargetError::kRealtimeError: return "realtime_error";
    case TargetError::kControlError: return "control_error";
    case TargetError::kGripperError: return "gripper_error";
    case TargetError::kNotConnected: return "not_connected";
  }
  return "unknown_error";
}

}  // namespace i2a::targets
