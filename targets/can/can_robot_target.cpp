#include "targets/can/can_robot_target.h"

#include <algorithm>
#include <cmath>
#include <ctime>

#include "robot/arm_kinematics.h"
#include "targets/can/can_arm_model.h"

namespace i2a::can {

using robot::JointVector;
using robot::kArmDof;
using targets::TargetError;

namespace {
constexpr double kTick = 1e-3;

// Claims the bus for one thread (run() or an idle-time gripper()/read_once()).
class BusClaim {
 public:
  explicit BusClaim(std::atomic<bool>* busy) : busy_(busy) {
    bool expected = false;
    owned_ = busy_->compare_exchange_strong(expected, true, std::memory_order_acquire);
  }
  ~BusClaim() {
    if (owned_) busy_->store(false, std::memory_order_release);
  }
  BusClaim(const BusClaim&) = delete;
  BusClaim& operator=(const BusClaim&) = delete;
  bool owned() const { return owned_; }

 private:
  std::atomic<bool>* busy_;
  bool owned_ = false;
};

void sleep_ms(int ms) {
  const timespec t{0, ms * 1000000L};
  nanosleep(&t, nullptr);
}
}  // namespace

CanRobotTarget::CanRobotTarget(const CanTargetConfig& config) : config_(config) {
  received_.fill(1);
}

Result<std::unique_ptr<CanRobotTarget>> CanRobotTarget::create(const CanTargetConfig& config) {
  const std::string name = "CAN target '" + config.arm.name + "': ";
  if (config.arm.joint_count != static_cast<size_t>(kArmDof)) {
    return Status::error(name + "the robot interface drives " + std::to_string(kArmDof) + " joints, the config has " +
                         std::to_string(config.arm.joint_count));
  }
  if (config.transport == nullptr) return Status::error(name + "no transport");
  if (config.max_missed_ticks < 1) return Status::error(name + "max_missed_ticks must be at least 1");
  Result<robot::ArmModel> model = arm_model_from_config(config.arm);
  if (!model.is_ok()) return model.status();
  std::unique_ptr<CanRobotTarget> t(new CanRobotTarget(config));
  t->model_ = model.value();
  t->arm_ = std::make_unique<CanArm>(config.arm, config.transport);
  I2A_RETURN_IF_ERROR(t->arm_->enable(&t->bus_).with_context(name));
  for (int j = 0; j < kArmDof; ++j) t->q_d_[j] = t->bus_.motors[j].q;
  if (config.arm.gripper.present) {
    const double g = t->bus_.motors[kArmDof].q;
    t->gripper_command_.store(g);
    t->gripper_target_.store(g);
    t->gripper_measured_.store(g);
  }
  return t;
}

double CanRobotTarget::width_to_angle(double width) const noexcept {
  const GripperConfig& g = config_.arm.gripper;
  return g.closed_rad + (g.open_rad - g.closed_rad) * std::clamp(width / g.max_width_m, 0.0, 1.0);
}

double CanRobotTarget::gripper_width() const noexcept {
  const GripperConfig& g = config_.arm.gripper;
  if (!g.present) return 0.0;
  return (gripper_measured_.load() - g.closed_rad) / (g.open_rad - g.closed_rad) * g.max_width_m;
}

void CanRobotTarget::fill_state(targets::RobotState* state) const noexcept {
  for (int j = 0; j < kArmDof; ++j) {
    state->q[j] = bus_.motors[j].q;
    state->dq[j] = bus_.motors[j].dq;
  }
  state->q_d = q_d_;
  state->dq_d = dq_d_;
  state->ddq_d = ddq_d_;
  state->time = time_;
  state->control_command_success_rate = static_cast<double>(received_count_) / static_cast<double>(received_.size());
  const robot::LinkFrames frames = robot::arm_forward_kinematics(model_, state->q);
  const Eigen::Matrix4d m = frames.flange.matrix();
  for (int c = 0; c < 4; ++c) {
    for (int r = 0; r < 4; ++r) state->O_T_EE[4 * c + r] = m(r, c);
  }
}

bool CanRobotTarget::exchange(const JointVector& q, const JointVector& dq, double dt) noexcept {
  CanArmCommand cmd;
  for (int j = 0; j < kArmDof; ++j) {
    const MotorConfig& m = config_.arm.joints[j].motor;
    cmd.motors[j] = MitCommand{q[j], std::clamp(dq[j], -m.max_velocity, m.max_velocity), m.kp, m.kd, 0.0};
  }
  if (config_.arm.gripper.present) {
    const MotorConfig& m = config_.arm.gripper.motor;
    const double step = gripper_speed_.load(std::memory_order_relaxed) * dt;
    const double target = gripper_target_.load(std::memory_order_relaxed);
    const double before = gripper_command_.load(std::memory_order_relaxed);
    const double next = std::clamp(before + std::clamp(target - before, -step, step), m.min_rad, m.max_rad);
    gripper_command_.store(next, std::memory_order_relaxed);
    cmd.motors[kArmDof] = MitCommand{next, (next - before) / dt, m.kp, m.kd, 0.0};
  }
  if (!arm_->cycle(cmd, &bus_)) return false;
  if (config_.arm.gripper.present) gripper_measured_.store(bus_.motors[kArmDof].q, std::memory_order_relaxed);
  return true;
}

TargetError CanRobotTarget::bus_error() const noexcept {
  switch (arm_->fault().kind) {
    case BusFaultKind::kNone: return TargetError::kNone;
    case BusFaultKind::kMotorTimeout: return TargetError::kCommunicationConstraintsViolation;
    case BusFaultKind::kBadCommand: return TargetError::kControlError;
    case BusFaultKind::kUnknownFrame:
    case BusFaultKind::kMalformedFrame:
    case BusFaultKind::kWrongDlc:
    case BusFaultKind::kErrorFrame:
    case BusFaultKind::kBusOff:
    case BusFaultKind::kSendFailed:
    case BusFaultKind::kTransportError: return TargetError::kNetworkError;
    case BusFaultKind::kFeedbackOutOfRange:
    case BusFaultKind::kFeedbackJump:
    case BusFaultKind::kMotorError:
    case BusFaultKind::kMotorDisabled: return TargetError::kControlError;
  }
  return TargetError::kControlError;
}

TargetError CanRobotTarget::stop_with(TargetError error) noexcept {
  arm_->safe_stop();
  error_state_ = error;
  dq_d_ = ddq_d_ = JointVector{};
  return error;
}

TargetError CanRobotTarget::read_once(targets::RobotState* state) noexcept {
  if (error_state_ == TargetError::kNone && !running_.load()) {
    BusClaim claim(&bus_busy_);
    // Outside a motion, refresh the state with one exchange holding the arm where it is.
    if (claim.owned() && !arm_->stopped() && !exchange(q_d_, JointVector{}, kTick)) stop_with(bus_error());
  }
  fill_state(state);
  return error_state_.load();
}

TargetError CanRobotTarget::run(targets::TickHandler& handler) noexcept {
  if (error_state_ != TargetError::kNone || arm_->stopped()) return TargetError::kControlError;
  // Wait out an idle-time gripper exchange before the motion owns the bus.
  for (bool expected = false; !bus_busy_.compare_exchange_weak(expected, true, std::memory_order_acquire);
       expected = false) {
    sleep_ms(1);
  }
  running_.store(true);
  for (int j = 0; j < kArmDof; ++j) q_d_[j] = bus_.motors[j].q;
  dq_d_ = ddq_d_ = JointVector{};
  int consecutive_missed = 0;
  TargetError result = TargetError::kNone;
  for (int64_t tick = 0;; ++tick) {
    int elapsed = 0;
    if (tick > 0) {
      elapsed = config_.pacer != nullptr ? config_.pacer->wait_next_tick() : 1;
      if (elapsed < 1) elapsed = 1;
      for (int i = 0; i < elapsed; ++i) {
        const uint8_t arrived = i == elapsed - 1 ? 1 : 0;
        received_count_ += arrived - received_[received_index_];
        received_[received_index_] = arrived;
        received_index_ = (received_index_ + 1) % static_cast<int>(received_.size());
      }
      missed_ticks_ += elapsed - 1;
      consecutive_missed = elapsed > 1 ? consecutive_missed + elapsed - 1 : 0;
      time_ += kTick * elapsed;
      if (consecutive_missed >= config_.max_missed_ticks) {
        result = stop_with(TargetError::kCommunicationConstraintsViolation);
        break;
      }
    }
    targets::RobotState state;
    fill_state(&state);
    const targets::JointCommand command = handler.on_tick(state, elapsed);
    const double dt = kTick * (elapsed > 0 ? elapsed : 1);
    TargetError error = TargetError::kNone;
    JointVector v{};
    for (int j = 0; j < kArmDof && error == TargetError::kNone; ++j) {
      const MotorConfig& m = config_.arm.joints[j].motor;
      const double q = command.q[j];
      if (!std::isfinite(q)) {
        error = TargetError::kNonFiniteCommand;
      } else if (tick == 0 && std::fabs(q - state.q[j]) > config_.start_pose_tolerance) {
        error = TargetError::kJointPositionMotionGeneratorStartPoseInvalid;
      } else if (q < m.min_rad || q > m.max_rad) {
        error = TargetError::kJointMotionGeneratorPositionLimitsViolation;
      } else {
        v[j] = tick == 0 ? 0.0 : (q - q_d_[j]) / dt;
        if (std::fabs(v[j]) > m.max_velocity) error = TargetError::kJointMotionGeneratorVelocityLimitsViolation;
      }
    }
    if (error != TargetError::kNone) {
      result = stop_with(error);
      break;
    }
    if (!exchange(command.q, v, dt)) {
      result = stop_with(bus_error());
      break;
    }
    // The state's desired derivatives are per call (one tick each, the
    // clock the loop runs on for a robot that holds over gaps); the motors
    // get the velocity over the periods that really passed (v above).
    for (int j = 0; j < kArmDof; ++j) {
      const double per_call = tick == 0 ? 0.0 : (command.q[j] - q_d_[j]) / kTick;
      ddq_d_[j] = (per_call - dq_d_[j]) / kTick;
      dq_d_[j] = per_call;
      q_d_[j] = command.q[j];
    }
    if (command.motion_finished) break;
  }
  dq_d_ = ddq_d_ = JointVector{};
  running_.store(false);
  bus_busy_.store(false, std::memory_order_release);
  return result;
}

TargetError CanRobotTarget::recover() noexcept {
  if (running_.load()) return TargetError::kControlError;
  BusClaim claim(&bus_busy_);
  if (!claim.owned()) return TargetError::kControlError;
  if (arm_->stopped()) {
    // A fresh arm: the stopped one keeps its fault for the report; motors are enabled anew.
    arm_ = std::make_unique<CanArm>(config_.arm, config_.transport);
    if (!arm_->enable(&bus_, true).is_ok()) {
      error_state_ = bus_error();
      return error_state_.load();
    }
    for (int j = 0; j < kArmDof; ++j) q_d_[j] = bus_.motors[j].q;
    if (config_.arm.gripper.present) {
      gripper_command_.store(bus_.motors[kArmDof].q);
      gripper_target_.store(bus_.motors[kArmDof].q);
    }
  }
  error_state_ = TargetError::kNone;
  return TargetError::kNone;
}

TargetError CanRobotTarget::gripper(const targets::GripperCommand& command) noexcept {
  using Kind = targets::GripperCommand::Kind;
  const GripperConfig& g = config_.arm.gripper;
  if (command.kind == Kind::kNone) return TargetError::kNone;
  if (!g.present) return TargetError::kGripperError;
  if (error_state_ != TargetError::kNone) return TargetError::kGripperError;
  double width = g.max_width_m;
  if (command.kind == Kind::kStop) {
    gripper_target_.store(gripper_measured_.load());
    return TargetError::kNone;
  }
  if (command.kind == Kind::kMove || command.kind == Kind::kGrasp) width = command.width;
  if (!std::isfinite(width) || !std::isfinite(command.speed) || command.speed <= 0.0 || width < 0.0 ||
      width > g.max_width_m) {
    return TargetError::kGripperError;
  }
  const double rad_per_m = std::fabs(g.open_rad - g.closed_rad) / g.max_width_m;
  const double target = width_to_angle(width);
  gripper_speed_.store(command.speed * rad_per_m);
  gripper_target_.store(target);
  const double tolerance = command.kind == Kind::kGrasp ? std::max(command.epsilon_inner, command.epsilon_outer) : 0.002;
  const int64_t timeout_ticks = 5000 + static_cast<int64_t>(1000.0 * g.max_width_m / command.speed);
  for (int64_t t = 0; t < timeout_ticks; ++t) {
    if (std::fabs(gripper_width() - width) <= tolerance && std::fabs(gripper_command_.load() - target) < 1e-9) {
      return TargetError::kNone;
    }
    if (running_.load()) {
      sleep_ms(1);  // run() steps the gripper
      continue;
    }
    BusClaim claim(&bus_busy_);
    if (!claim.owned()) {
      sleep_ms(1);
      continue;
    }
    if (arm_->stopped() || !exchange(q_d_, JointVector{}, kTick)) {
      stop_with(bus_error());
      return TargetError::kGripperError;
    }
    sleep_ms(1);
  }
  return TargetError::kGripperError;
}

}  // namespace i2a::can
