#include "targets/can/simulated_motors.h"

#include <linux/can/error.h>

#include <algorithm>
#include <cmath>
#include <cstring>

namespace i2a::can {
namespace {

constexpr double kInertia = 0.02;   // kg m^2, output side
constexpr double kFriction = 0.05;  // N m s / rad
constexpr int kSubsteps = 4;
constexpr double kMaxRealTimeStep = 0.05;  // s: a longer silence is a stalled host, not motion
constexpr double kMaxRealTimeSubstep = 0.0025;  // s

struct FaultName {
  SimFaultKind kind;
  const char* name;
};
constexpr FaultName kFaultNames[] = {
    {SimFaultKind::kNone, "none"},
    {SimFaultKind::kSilent, "silent"},
    {SimFaultKind::kErrorState, "error_state"},
    {SimFaultKind::kDisabledState, "disabled_state"},
    {SimFaultKind::kWrongDlc, "wrong_dlc"},
    {SimFaultKind::kWrongIdByte, "wrong_id_byte"},
    {SimFaultKind::kOutOfRange, "out_of_range"},
    {SimFaultKind::kJump, "jump"},
    {SimFaultKind::kOverTemperature, "over_temperature"},
    {SimFaultKind::kErrorFrame, "error_frame"},
    {SimFaultKind::kBusOff, "bus_off"},
    {SimFaultKind::kUnknownFrame, "unknown_frame"},
};

}  // namespace

bool parse_sim_fault_kind(std::string_view name, SimFaultKind* kind) {
  for (const FaultName& f : kFaultNames) {
    if (name == f.name) {
      *kind = f.kind;
      return true;
    }
  }
  return false;
}

const char* sim_fault_kind_name(SimFaultKind kind) {
  for (const FaultName& f : kFaultNames) {
    if (f.kind == kind) return f.name;
  }
  return "?";
}

SimulatedMotors::SimulatedMotors(const ArmConfig& config, CanTransport* transport, double dt_s)
    : transport_(transport), fd_(config.bus.fd), dt_(dt_s) {
  for (size_t i = 0; i < config.joint_count; ++i) {
    const MotorConfig& m = config.joints[i].motor;
    specs_[count_] = Spec{m.model, m.send_id, m.recv_id};
    // Start in the middle of the joint range, so the arm's limits hold from the first feedback.
    motors_[count_].q = (0.5 * (m.min_rad + m.max_rad) - m.offset_rad) * m.direction;
    ++count_;
  }
  if (config.gripper.present) {
    const MotorConfig& m = config.gripper.motor;
    specs_[count_] = Spec{m.model, m.send_id, m.recv_id};
    motors_[count_].q = (config.gripper.open_rad - m.offset_rad) * m.direction;
    ++count_;
  }
}

bool SimulatedMotors::fault_active(size_t i) const {
  return fault_.kind != SimFaultKind::kNone && fault_.motor == i && motors_[i].mit_commands > fault_.after_commands;
}

void SimulatedMotors::step(size_t i, const MitCommand& c) {
  SimMotor& m = motors_[i];
  const MotorModel& model = *specs_[i].model;
  double dt = dt_;
  int substeps = kSubsteps;
  if (real_time_) {
    const int64_t now = monotonic_ns();
    const int64_t since = last_command_ns_[i] != 0 ? now - last_command_ns_[i] : 0;
    last_command_ns_[i] = now;
    dt = std::clamp(static_cast<double>(since) * 1e-9, 0.0, kMaxRealTimeStep);
    // Steps of at most 2.5 ms keep the semi-implicit integration stable for
    // every gain the models allow (kp 500, kd 5 on 0.02 kg m^2) and cheap
    // under emulation, where a late host sends its commands tens of ms apart.
    substeps = std::max(kSubsteps, static_cast<int>(std::ceil(dt / kMaxRealTimeSubstep)));
  }
  const double h = dt / substeps;
  for (int s = 0; s < substeps; ++s) {
    double tau = 0.0;
    if (m.enabled) {
      tau = std::clamp(c.kp * (c.q - m.q) + c.kd * (c.dq - m.dq) + c.tau, -model.t_max, model.t_max);
    }
    m.tau = tau;
    m.dq += h * (tau - kFriction * m.dq) / kInertia;
    m.dq = std::clamp(m.dq, -model.v_max, model.v_max);
    m.q = std::clamp(m.q + h * m.dq, -model.p_max, model.p_max);
  }
}

bool SimulatedMotors::reply(size_t i) {
  const Spec& spec = specs_[i];
  const SimMotor& m = motors_[i];
  const bool active = fault_active(i);
  if (active && fault_.kind == SimFaultKind::kSilent) return true;
  MotorFeedback fb;
  fb.motor_id = feedback_id_byte(spec.model->family, spec.send_id);
  fb.state = spec.model->family == MotorFamily::kDamiao ? (m.enabled ? 0x1 : 0x0) : 0x0;
  fb.q = m.q;
  fb.dq = m.dq;
  fb.tau = m.tau;
  fb.temp_mos_c = 31;
  fb.temp_rotor_c = 29;
  BusFrame f;
  f.fd = fd_;
  f.frame.can_id = spec.recv_id;
  f.frame.len = kMitPayloadBytes;
  if (active) {
    switch (fault_.kind) {
      case SimFaultKind::kErrorState: fb.state = fault_.code; break;
      case SimFaultKind::kDisabledState: fb.state = 0x0; break;
      case SimFaultKind::kOutOfRange: fb.q = spec.model->p_max; break;
      case SimFaultKind::kJump: fb.q = m.q + 0.5; break;
      case SimFaultKind::kOverTemperature: fb.temp_mos_c = fb.temp_rotor_c = 110; break;
      case SimFaultKind::kWrongDlc: f.frame.len = 6; break;
      case SimFaultKind::kWrongIdByte: fb.motor_id = static_cast<uint8_t>((fb.motor_id + 1) & 0x0F); break;
      default: break;
    }
  }
  const MitPayload p = encode_feedback(*spec.model, fb);
  std::memcpy(f.frame.data, p.data(), p.size());
  if (active && !bus_fault_sent_ &&
      (fault_.kind == SimFaultKind::kErrorFrame || fault_.kind == SimFaultKind::kBusOff ||
       fault_.kind == SimFaultKind::kUnknownFrame)) {
    bus_fault_sent_ = true;
    BusFrame e;
    if (fault_.kind == SimFaultKind::kUnknownFrame) {
      e.fd = fd_;
      e.frame.can_id = 0x5A5;
      e.frame.len = 8;
    } else {
      // The kernel's error frames are classic frames of CAN_ERR_DLC bytes.
      e.frame.len = CAN_ERR_DLC;
      if (fault_.kind == SimFaultKind::kBusOff) {
        e.frame.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF;
      } else {
        e.frame.can_id = CAN_ERR_FLAG | CAN_ERR_CRTL;
        e.frame.data[1] = CAN_ERR_CRTL_RX_PASSIVE;
      }
    }
    queue(e);
  }
  queue(f);
  return true;
}

void SimulatedMotors::queue(const BusFrame& frame) {
  if (pending_count_ == pending_.size()) flush();
  pending_[pending_count_++] = frame;
  if (!batch_replies_) flush();
}

void SimulatedMotors::flush() {
  size_t sent = 0;
  // A host that went away is not the motors' problem: keep reading what it sent.
  if (pending_count_ > 0 && transport_->send_batch(pending_.data(), pending_count_, &sent) != TxOutcome::kSent) {
    send_failures_ += static_cast<uint32_t>(pending_count_ - sent);
  }
  if (pending_count_ > 0 && batch_start_ns_ != 0) {
    const int64_t busy = monotonic_ns() - batch_start_ns_;
    ++batches_;
    batch_busy_ns_ += busy;
    max_batch_busy_ns_ = std::max(max_batch_busy_ns_, busy);
  }
  batch_start_ns_ = 0;
  pending_count_ = 0;
}

bool SimulatedMotors::handle(const BusFrame& frame) {
  const canid_t id = frame.frame.can_id;
  if ((id & (CAN_ERR_FLAG | CAN_EFF_FLAG | CAN_RTR_FLAG)) != 0) return true;
  for (size_t i = 0; i < count_; ++i) {
    if (specs_[i].send_id != id) continue;
    SimMotor& m = motors_[i];
    ++m.frames;
    ReceivedKind kind = ReceivedKind::kMalformed;
    SpecialCommand special;
    if (frame.frame.len != kMitPayloadBytes) {
      kind = ReceivedKind::kMalformed;
    } else if (is_special_command(frame.frame.data, frame.frame.len, &special)) {
      switch (special) {
        case SpecialCommand::kEnable: kind = ReceivedKind::kEnable; m.enabled = true; break;
        case SpecialCommand::kDisable: kind = ReceivedKind::kDisable; m.enabled = false; break;
        case SpecialCommand::kSetZero: kind = ReceivedKind::kSetZero; m.q = 0.0; break;
        case SpecialCommand::kClearError:
          kind = ReceivedKind::kClearError;
          ++m.clear_errors;
          // A latched error state is cleared, as the real motors do.
          if (fault_.kind == SimFaultKind::kErrorState && fault_.motor == i) fault_.kind = SimFaultKind::kNone;
          break;
      }
    } else {
      kind = ReceivedKind::kMit;
      m.last_mit = decode_mit_command(*specs_[i].model, frame.frame.data);
      ++m.mit_commands;
      step(i, m.last_mit);
    }
    m.last_kinds[1] = m.last_kinds[0];
    m.last_kinds[0] = kind;
    if (kind == ReceivedKind::kMalformed) return true;  // real motors ignore what they cannot parse
    return reply(i);
  }
  return true;
}

bool SimulatedMotors::serve_until(int64_t deadline_ns) {
  for (;;) {
    BusFrame frame;
    // With replies pending, take only what is already queued (deadline 0:
    // no wait), then answer the whole batch before waiting again.
    const bool answering = pending_count_ > 0;
    const RxOutcome r = transport_->receive(&frame, answering ? 0 : deadline_ns);
    if (r == RxOutcome::kFrame && !answering && pending_count_ == 0) batch_start_ns_ = monotonic_ns();
    if (r == RxOutcome::kFrame && handle(frame)) continue;
    if (r == RxOutcome::kFrame) {
      flush();
      return false;
    }
    flush();
    if (r == RxOutcome::kError) return false;
    if (!answering) return true;
  }
}

}  // namespace i2a::can
