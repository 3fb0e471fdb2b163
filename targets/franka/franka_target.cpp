#include "targets/franka/franka_target.h"

#include <array>
#include <cmath>
#include <exception>

#include <franka/control_types.h>
#include <franka/duration.h>
#include <franka/exception.h>
#include <franka/gripper.h>
#include <franka/lowpass_filter.h>
#include <franka/robot.h>
#include <franka/robot_state.h>

namespace i2a::targets {
namespace {

void convert(const franka::RobotState& in, RobotState* out) {
  out->q = in.q;
  out->dq = in.dq;
  out->q_d = in.q_d;
  out->dq_d = in.dq_d;
  out->ddq_d = in.ddq_d;
  out->O_T_EE = in.O_T_EE;
  out->time = in.time.toSec();
  out->control_command_success_rate = in.control_command_success_rate;
}

franka::RealtimeConfig realtime_config(control::RtMode mode) {
  return mode == control::RtMode::kEnforce ? franka::RealtimeConfig::kEnforce : franka::RealtimeConfig::kIgnore;
}

}  // namespace

FrankaTarget::FrankaTarget(const FrankaConfig& config) : config_(config) {}
FrankaTarget::~FrankaTarget() = default;

Status FrankaTarget::connect(const FrankaConfig& config, std::unique_ptr<FrankaTarget>* out) {
  std::unique_ptr<FrankaTarget> target(new FrankaTarget(config));
  try {
    target->robot_ = std::make_unique<franka::Robot>(config.host, realtime_config(config.rt));
    if (config.with_gripper) target->gripper_ = std::make_unique<franka::Gripper>(config.host);
  } catch (const std::exception& e) {
    return Status::error("franka '" + config.host + "': cannot connect: " + e.what());
  }
  *out = std::move(target);
  return Status::ok();
}

TargetError FrankaTarget::classify_control_error(const std::string& message) noexcept {
  // The reflex names libfranka puts in the message, most specific first.
  static constexpr std::array<std::pair<const char*, TargetError>, 6> kNames = {{
      {"joint_position_motion_generator_start_pose_invalid", TargetError::kJointPositionMotionGeneratorStartPoseInvalid},
      {"joint_motion_generator_position_limits_violation", TargetError::kJointMotionGeneratorPositionLimitsViolation},
      {"joint_motion_generator_velocity_limits_violation", TargetError::kJointMotionGeneratorVelocityLimitsViolation},
      {"joint_motion_generator_velocity_discontinuity", TargetError::kJointMotionGeneratorVelocityDiscontinuity},
      {"joint_motion_generator_acceleration_discontinuity", TargetError::kJointMotionGeneratorAccelerationDiscontinuity},
      {"communication_constraints_violation", TargetError::kCommunicationConstraintsViolation},
  }};
  for (const auto& [name, error] : kNames) {
    if (message.find(name) != std::string::npos) return error;
  }
  return TargetError::kControlError;
}

TargetError FrankaTarget::read_once(RobotState* state) noexcept {
  try {
    convert(robot_->readOnce(), state);
    return TargetError::kNone;
  } catch (const franka::NetworkException& e) {
    last_error_ = e.what();
    return TargetError::kNetworkError;
  } catch (const std::exception& e) {
    last_error_ = e.what();
    return TargetError::kControlError;
  }
}

TargetError FrankaTarget::run(TickHandler& handler) noexcept {
  last_error_.clear();
  bool refused_non_finite = false;
  auto callback = [&](const franka::RobotState& robot_state, franka::Duration period) -> franka::JointPositions {
    RobotState state;
    convert(robot_state, &state);
    const JointCommand command = handler.on_tick(state, static_cast<int>(period.toMSec()));
    for (double x : command.q) {
      if (!std::isfinite(x)) {
        // Never sent: hold the last command and end the motion.
        refused_non_finite = true;
        return franka::MotionFinished(franka::JointPositions(robot_state.q_d));
      }
    }
    franka::JointPositions positions(command.q);
    return command.motion_finished ? franka::MotionFinished(positions) : positions;
  };
  try {
    robot_->control(callback, franka::ControllerMode::kJointImpedance, /*limit_rate=*/false,
                    franka::kMaxCutoffFrequency);
  } catch (const franka::ControlException& e) {
    last_error_ = e.what();
    return classify_control_error(last_error_);
  } catch (const franka::NetworkException& e) {
    last_error_ = e.what();
    return TargetError::kNetworkError;
  } catch (const franka::RealtimeException& e) {
    last_error_ = e.what();
    return TargetError::kRealtimeError;
  } catch (const std::exception& e) {
    last_error_ = e.what();
    return TargetError::kControlError;
  }
  return refused_non_finite ? TargetError::kNonFiniteCommand : TargetError::kNone;
}

TargetError FrankaTarget::recover() noexcept {
  try {
    robot_->automaticErrorRecovery();
    return TargetError::kNone;
  } catch (const std::exception& e) {
    last_error_ = e.what();
    return TargetError::kControlError;
  }
}

TargetError FrankaTarget::gripper(const GripperCommand& command) noexcept {
  if (command.kind == GripperCommand::Kind::kNone) return TargetError::kNone;
  if (!gripper_) return TargetError::kGripperError;
  try {
    bool ok = true;
    switch (command.kind) {
      case GripperCommand::Kind::kNone: break;
      case GripperCommand::Kind::kMove: ok = gripper_->move(command.width, command.speed); break;
      case GripperCommand::Kind::kGrasp:
        ok = gripper_->grasp(command.width, command.speed, command.force, command.epsilon_inner,
                             command.epsilon_outer);
        break;
      case GripperCommand::Kind::kHoming: ok = gripper_->homing(); break;
      case GripperCommand::Kind::kStop: ok = gripper_->stop(); break;
    }
    return ok ? TargetError::kNone : TargetError::kGripperError;
  } catch (const std::exception& e) {
    last_error_ = e.what();
    return TargetError::kGripperError;
  }
}

}  // namespace i2a::targets
