#include "targets/sim/sim_target.h"

#include <cmath>

#include "motion/joint_limits.h"
#include "motion/rate_limit.h"
#include "robot/franka_kinematics.h"
#include "robot/arm_kinematics.h"
#include "robot/franka_model.h"

namespace i2a::targets {

using robot::JointVector;
using robot::kArmDof;

SimTarget::SimTarget(const SimConfig& config) : config_(config) {
  set_joint_positions(config.initial_q);
  received_.fill(1);
  received_count_ = static_cast<int>(received_.size());
  gripper_width_ = config.gripper_initial_width;
}

void SimTarget::set_joint_positions(const JointVector& q) noexcept {
  q_ = q;
  q_d_ = q;
  dq_ = dq_d_ = ddq_d_ = JointVector{};
}

void SimTarget::fill_state(RobotState* state) const noexcept {
  state->q = q_;
  state->dq = dq_;
  state->q_d = q_d_;
  state->dq_d = dq_d_;
  state->ddq_d = ddq_d_;
  state->time = time_;
  state->control_command_success_rate = static_cast<double>(received_count_) / static_cast<double>(received_.size());
  const Eigen::Isometry3d pose = robot::arm_tcp_pose(config_.model, q_);
  const Eigen::Matrix4d& m = pose.matrix();
  for (int c = 0; c < 4; ++c) {
    for (int r = 0; r < 4; ++r) state->O_T_EE[4 * c + r] = m(r, c);
  }
}

TargetError SimTarget::read_once(RobotState* state) noexcept {
  fill_state(state);
  return TargetError::kNone;
}

void SimTarget::note_ticks(int elapsed) noexcept {
  // elapsed - 1 ticks without a command, then this one with.
  for (int i = 0; i < elapsed; ++i) {
    const uint8_t arrived = i == elapsed - 1 ? 1 : 0;
    received_count_ += arrived - received_[received_index_];
    received_[received_index_] = arrived;
    received_index_ = (received_index_ + 1) % static_cast<int>(received_.size());
  }
}

TargetError SimTarget::check_command(const JointVector& q_c, int elapsed, bool first) noexcept {
  auto fail = [this](TargetError error, int joint, double value, double limit) {
    report_.error = error;
    report_.joint = joint;
    report_.value = value;
    report_.limit = limit;
    return error;
  };
  for (int j = 0; j < kArmDof; ++j) {
    if (!std::isfinite(q_c[j])) return fail(TargetError::kNonFiniteCommand, j, q_c[j], 0.0);
  }
  if (first) {
    for (int j = 0; j < kArmDof; ++j) {
      if (std::abs(q_c[j] - q_[j]) > config_.start_pose_tolerance) {
        return fail(TargetError::kJointPositionMotionGeneratorStartPoseInvalid, j, q_c[j], q_[j]);
      }
    }
  }
  const robot::ArmModel& position = config_.model;
  for (int j = 0; j < kArmDof; ++j) {
    if (q_c[j] < position.lower[j]) {
      return fail(TargetError::kJointMotionGeneratorPositionLimitsViolation, j, q_c[j], position.lower[j]);
    }
    if (q_c[j] > position.upper[j]) {
      return fail(TargetError::kJointMotionGeneratorPositionLimitsViolation, j, q_c[j], position.upper[j]);
    }
  }
  (void)elapsed;  // missed ticks were carried on: the command is one tick after
  const double dt = motion::kTickSeconds;
  const motion::VelocityBounds velocity = motion::controller_velocity_bounds(config_.model, q_d_);
  const motion::DerivativeLimits limits = motion::controller_derivative_limits(config_.model);
  for (int j = 0; j < kArmDof; ++j) {
    const double v = (q_c[j] - q_d_[j]) / dt;
    const double a = (v - dq_d_[j]) / dt;
    const double jerk = (a - ddq_d_[j]) / dt;
    if (v > velocity.upper[j] || v < velocity.lower[j]) {
      return fail(TargetError::kJointMotionGeneratorVelocityLimitsViolation, j, v,
                  v > 0 ? velocity.upper[j] : velocity.lower[j]);
    }
    // The controller's names: an acceleration over the limit is a velocity
    // discontinuity, a jerk over the limit an acceleration discontinuity.
    if (std::abs(a) > limits.acceleration[j]) {
      return fail(TargetError::kJointMotionGeneratorVelocityDiscontinuity, j, a, limits.acceleration[j]);
    }
    if (std::abs(jerk) > limits.jerk[j]) {
      return fail(TargetError::kJointMotionGeneratorAccelerationDiscontinuity, j, jerk, limits.jerk[j]);
    }
  }
  return TargetError::kNone;
}

TargetError SimTarget::run(TickHandler& handler) noexcept {
  report_ = SimMotionReport{};
  if (error_state_ != TargetError::kNone) {
    report_.error = TargetError::kControlError;
    return TargetError::kControlError;  // in reflex: recover() first
  }
  dq_d_ = ddq_d_ = dq_ = JointVector{};
  q_d_ = q_;
  int consecutive_missed = 0;
  for (int64_t tick = 0;; ++tick) {
    int elapsed = 0;
    if (tick > 0) {
      elapsed = config_.pacer != nullptr ? config_.pacer->wait_next_tick() : 1;
      if (elapsed < 1) elapsed = 1;
      note_ticks(elapsed);
      report_.missed_ticks += elapsed - 1;
      consecutive_missed = elapsed > 1 ? consecutive_missed + elapsed - 1 : 0;
      time_ += motion::kTickSeconds * elapsed;
      if (consecutive_missed >= config_.max_missed_ticks) {
        report_.error = TargetError::kCommunicationConstraintsViolation;
        report_.value = consecutive_missed;
        report_.limit = config_.max_missed_ticks;
        error_state_ = report_.error;
        dq_ = dq_d_ = ddq_d_ = JointVector{};
        return report_.error;
      }
    }
    if (elapsed > 1) {
      // Lost packets: the controller carries the last command on with
      // constant acceleration; the next command is checked against that.
      const motion::CommandHistory carried =
          motion::extrapolate(motion::CommandHistory{q_d_, dq_d_, ddq_d_}, elapsed - 1);
      q_d_ = carried.q;
      dq_d_ = carried.dq;
      q_ = q_d_;
      dq_ = dq_d_;
    }
    RobotState state;
    fill_state(&state);
    const JointCommand command = handler.on_tick(state, elapsed);
    const TargetError error = check_command(command.q, elapsed, tick == 0);
    report_.ticks = tick + 1;
    if (error != TargetError::kNone) {
      // A reflex: the arm brakes where it is; the motion ends with the error.
      error_state_ = error;
      dq_ = dq_d_ = ddq_d_ = JointVector{};
      return error;
    }
    const double dt = motion::kTickSeconds;
    for (int j = 0; j < kArmDof; ++j) {
      const double v = (command.q[j] - q_d_[j]) / dt;
      const double a = (v - dq_d_[j]) / dt;
      ddq_d_[j] = a;
      dq_d_[j] = v;
      q_d_[j] = command.q[j];
    }
    q_ = q_d_;
    dq_ = dq_d_;
    if (command.motion_finished) {
      dq_ = dq_d_ = ddq_d_ = JointVector{};
      return TargetError::kNone;
    }
  }
}

TargetError SimTarget::recover() noexcept {
  error_state_ = TargetError::kNone;
  return TargetError::kNone;
}

TargetError SimTarget::gripper(const GripperCommand& command) noexcept {
  switch (command.kind) {
    case GripperCommand::Kind::kNone: return TargetError::kNone;
    case GripperCommand::Kind::kHoming:
      gripper_width_ = robot::kMaxGripperOpening;
      gripper_holding_ = false;
      return TargetError::kNone;
    case GripperCommand::Kind::kStop: return TargetError::kNone;
    case GripperCommand::Kind::kMove:
    case GripperCommand::Kind::kGrasp: break;
  }
  if (!std::isfinite(command.width) || command.width < 0.0 || command.width > robot::kMaxGripperOpening ||
      !(command.speed > 0.0) || !std::isfinite(command.speed)) {
    return TargetError::kGripperError;  // franka::Gripper rejects these too
  }
  if (command.kind == GripperCommand::Kind::kGrasp && (!(command.force > 0.0) || !std::isfinite(command.force))) {
    return TargetError::kGripperError;
  }
  gripper_width_ = command.width;
  gripper_holding_ = command.kind == GripperCommand::Kind::kGrasp;
  return TargetError::kNone;
}

}  // namespace i2a::targets
