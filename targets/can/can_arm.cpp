#include "targets/can/can_arm.h"

#include <linux/can/error.h>

#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>

namespace i2a::can {

CanArm::CanArm(const ArmConfig& config, CanTransport* transport)
    : config_(config), transport_(transport),
      motor_count_(config.joint_count + (config.gripper.present ? 1 : 0)) {
  last_.motor_count = motor_count_;
}

const MotorConfig& CanArm::motor_config(size_t i) const {
  return i < config_.joint_count ? config_.joints[i].motor : config_.gripper.motor;
}

void CanArm::raise(BusFaultKind kind, int motor, uint32_t can_id, const char* format, ...) {
  if (fault_.kind != BusFaultKind::kNone) return;  // the first fault is the cause
  fault_.kind = kind;
  fault_.motor = motor;
  fault_.can_id = can_id;
  int n = std::snprintf(fault_.message.data(), fault_.message.size(), "%s: ", bus_fault_name(kind));
  if (n < 0) n = 0;
  va_list args;
  va_start(args, format);
  std::vsnprintf(fault_.message.data() + n, fault_.message.size() - static_cast<size_t>(n), format, args);
  va_end(args);
}

MitCommand CanArm::to_motor(size_t i, const MitCommand& j) const {
  const MotorConfig& m = motor_config(i);
  const double dir = m.direction;
  return MitCommand{(j.q - m.offset_rad) * dir, j.dq * dir, j.kp, j.kd, j.tau * dir};
}

bool CanArm::send_payload(size_t i, const MitPayload& payload, int64_t* tx_realtime_ns) {
  BusFrame f;
  f.fd = config_.bus.fd;
  f.frame.can_id = motor_config(i).send_id;
  f.frame.len = kMitPayloadBytes;
  if (f.fd) f.frame.flags = CANFD_BRS;
  std::memcpy(f.frame.data, payload.data(), payload.size());
  if (tx_realtime_ns != nullptr) *tx_realtime_ns = realtime_ns();
  const TxOutcome out = transport_->send(f);
  if (out == TxOutcome::kSent) return true;
  raise(BusFaultKind::kSendFailed, static_cast<int>(i), f.frame.can_id, "motor %zu (id 0x%03X): %s", i,
        f.frame.can_id, transport_->last_error());
  return false;
}

bool CanArm::accept_feedback(const BusFrame& frame, bool expect_enabled,
                             const std::array<int64_t, kMaxCanMotors>& tx_ns, CanArmState* state, int* motor_out) {
  const canid_t id = frame.frame.can_id;
  *motor_out = -1;
  if ((id & CAN_ERR_FLAG) != 0) {
    if ((id & CAN_ERR_BUSOFF) != 0) {
      raise(BusFaultKind::kBusOff, -1, id, "the controller went bus-off (error class 0x%08X)", id & CAN_ERR_MASK);
    } else {
      raise(BusFaultKind::kErrorFrame, -1, id, "error class 0x%08X, data %02X %02X %02X %02X", id & CAN_ERR_MASK,
            frame.frame.data[1], frame.frame.data[2], frame.frame.data[3], frame.frame.data[4]);
    }
    return false;
  }
  if ((id & (CAN_EFF_FLAG | CAN_RTR_FLAG)) != 0) {
    raise(BusFaultKind::kMalformedFrame, -1, id, "%s frame id 0x%08X on a bus of standard-id motors",
          (id & CAN_RTR_FLAG) != 0 ? "remote" : "extended", id & CAN_EFF_MASK);
    return false;
  }
  int motor = -1;
  for (size_t i = 0; i < motor_count_; ++i) {
    if (motor_config(i).recv_id == id) motor = static_cast<int>(i);
  }
  if (motor < 0) {
    raise(BusFaultKind::kUnknownFrame, -1, id, "frame id 0x%03X belongs to no motor of arm '%s'", id,
          config_.name.c_str());
    return false;
  }
  const size_t i = static_cast<size_t>(motor);
  const MotorConfig& mc = motor_config(i);
  const MotorModel& model = *mc.model;
  if (frame.fd && !config_.bus.fd) {
    raise(BusFaultKind::kMalformedFrame, motor, id, "motor %zu (id 0x%03X): CAN FD frame on a classic bus", i, id);
    return false;
  }
  MotorFeedback fb;
  const FeedbackDecode d = decode_feedback(model, feedback_id_byte(model.family, mc.send_id), frame.frame.data,
                                           frame.frame.len, &fb);
  if (d == FeedbackDecode::kWrongLength) {
    raise(BusFaultKind::kWrongDlc, motor, id, "motor %zu (id 0x%03X): feedback of %u bytes, expected 8", i, id,
          static_cast<unsigned>(frame.frame.len));
    return false;
  }
  if (d == FeedbackDecode::kWrongMotorId) {
    raise(BusFaultKind::kMalformedFrame, motor, id, "motor %zu (id 0x%03X): D0 names motor %u, expected %u", i, id,
          static_cast<unsigned>(fb.motor_id), static_cast<unsigned>(feedback_id_byte(model.family, mc.send_id)));
    return false;
  }
  if (is_fault_state(model.family, fb.state)) {
    raise(BusFaultKind::kMotorError, motor, id, "motor %zu (id 0x%03X, %s) reports state 0x%X (%s)", i, id,
          model.name, static_cast<unsigned>(fb.state), state_name(model.family, fb.state));
    return false;
  }
  if (expect_enabled && !is_enabled_state(model.family, fb.state)) {
    raise(BusFaultKind::kMotorDisabled, motor, id, "motor %zu (id 0x%03X) reports state 0x%X (%s), expected enabled",
          i, id, static_cast<unsigned>(fb.state), state_name(model.family, fb.state));
    return false;
  }
  const double dir = mc.direction;
  const double q = fb.q * dir + mc.offset_rad;
  const double dq = fb.dq * dir;
  const double margin = config_.bus.feedback_margin_rad;
  if (q < mc.min_rad - margin || q > mc.max_rad + margin) {
    raise(BusFaultKind::kFeedbackOutOfRange, motor, id,
          "motor %zu (id 0x%03X): position %.4f rad outside the limits [%.4f, %.4f] + margin %.3f", i, id, q,
          mc.min_rad, mc.max_rad, margin);
    return false;
  }
  if (std::fabs(dq) > 1.5 * mc.max_velocity) {
    raise(BusFaultKind::kFeedbackOutOfRange, motor, id,
          "motor %zu (id 0x%03X): velocity %.3f rad/s beyond 1.5 x max_velocity %.3f", i, id, dq, mc.max_velocity);
    return false;
  }
  const int hottest = fb.temp_mos_c > fb.temp_rotor_c ? fb.temp_mos_c : fb.temp_rotor_c;
  if (hottest > config_.bus.max_temperature_c) {
    raise(BusFaultKind::kFeedbackOutOfRange, motor, id, "motor %zu (id 0x%03X): temperature %d C above %d C", i, id,
          hottest, config_.bus.max_temperature_c);
    return false;
  }
  if (have_previous_[i] && std::fabs(q - last_.motors[i].q) > config_.bus.max_position_jump_rad) {
    raise(BusFaultKind::kFeedbackJump, motor, id,
          "motor %zu (id 0x%03X): position jumped %.4f rad (from %.4f to %.4f), limit %.4f", i, id,
          q - last_.motors[i].q, last_.motors[i].q, q, config_.bus.max_position_jump_rad);
    return false;
  }
  CanMotorState& s = state->motors[i];
  s.q = q;
  s.dq = dq;
  s.tau = fb.tau * dir;
  s.temp_mos_c = fb.temp_mos_c;
  s.temp_rotor_c = fb.temp_rotor_c;
  s.state = fb.state;
  s.rx_time_ns = frame.rx_time_ns;
  s.round_trip_ns = tx_ns[i] != 0 ? frame.rx_time_ns - tx_ns[i] : 0;
  *motor_out = motor;
  return true;
}

bool CanArm::collect(std::array<bool, kMaxCanMotors>* pending, const std::array<int64_t, kMaxCanMotors>& tx_ns,
                     int64_t deadline_ns, bool expect_enabled, CanArmState* state) {
  size_t left = 0;
  for (size_t i = 0; i < motor_count_; ++i) left += (*pending)[i] ? 1 : 0;
  while (left > 0) {
    BusFrame frame;
    const RxOutcome r = transport_->receive(&frame, deadline_ns);
    if (r == RxOutcome::kTimeout) break;
    if (r == RxOutcome::kError) {
      raise(BusFaultKind::kTransportError, -1, 0, "%s", transport_->last_error());
      return false;
    }
    int motor = -1;
    if (!accept_feedback(frame, expect_enabled, tx_ns, state, &motor)) return false;
    if ((*pending)[static_cast<size_t>(motor)]) {
      (*pending)[static_cast<size_t>(motor)] = false;
      --left;
    }
  }
  for (size_t i = 0; i < motor_count_; ++i) {
    if ((*pending)[i]) {
      raise(BusFaultKind::kMotorTimeout, static_cast<int>(i), motor_config(i).recv_id,
            "motor %zu (send id 0x%03X, feedback id 0x%03X) did not answer within %lld us", i, motor_config(i).send_id,
            motor_config(i).recv_id, static_cast<long long>(config_.bus.reply_timeout_ns / 1000));
      return false;
    }
  }
  return true;
}

Status CanArm::enable(CanArmState* state, bool clear_errors) {
  if (stopped_) return Status::error("CAN arm '" + config_.name + "': already stopped (" + fault_.message.data() + ")");
  if (clear_errors) {
    size_t sent = 0;
    for (size_t i = 0; i < motor_count_; ++i) {
      if (motor_config(i).model->family != MotorFamily::kDamiao) continue;
      if (!send_payload(i, encode_special(SpecialCommand::kClearError), nullptr)) {
        safe_stop();
        return Status::error("CAN arm '" + config_.name + "': clear error failed: " + fault_.message.data());
      }
      ++sent;
    }
    // Their answers (state frames, possibly still naming the old fault) are not the state to start from.
    BusFrame frame;
    const int64_t deadline = monotonic_ns() + config_.bus.reply_timeout_ns;
    for (size_t n = 0; n < sent && transport_->receive(&frame, deadline) == RxOutcome::kFrame; ++n) {
    }
  }
  std::array<bool, kMaxCanMotors> pending{};
  std::array<int64_t, kMaxCanMotors> tx{};
  const int64_t start = monotonic_ns();
  bool ok = true;
  for (size_t i = 0; i < motor_count_ && ok; ++i) {
    pending[i] = true;
    ok = send_payload(i, encode_special(SpecialCommand::kEnable), &tx[i]);
  }
  // The reply to enable may still say "disabled" on some firmwares; it only has to be fault-free.
  if (ok) ok = collect(&pending, tx, start + config_.bus.reply_timeout_ns * 10, false, &last_);
  if (!ok) {
    safe_stop();
    return Status::error("CAN arm '" + config_.name + "': enable failed: " + fault_.message.data());
  }
  have_previous_.fill(true);
  last_.motor_count = motor_count_;
  last_.cycle_ns = monotonic_ns() - start;
  *state = last_;
  return Status::ok();
}

bool CanArm::cycle(const CanArmCommand& command, CanArmState* state) {
  if (stopped_) return false;
  for (size_t i = 0; i < motor_count_; ++i) {
    const MotorConfig& m = motor_config(i);
    const MitCommand& c = command.motors[i];
    const bool finite = std::isfinite(c.q) && std::isfinite(c.dq) && std::isfinite(c.kp) && std::isfinite(c.kd) &&
                        std::isfinite(c.tau);
    const bool inside = finite && c.q >= m.min_rad && c.q <= m.max_rad && std::fabs(c.dq) <= m.max_velocity &&
                        std::fabs(c.tau) <= m.max_torque && c.kp >= 0.0 && c.kp <= m.model->kp_max && c.kd >= 0.0 &&
                        c.kd <= m.model->kd_max;
    if (!inside) {
      raise(BusFaultKind::kBadCommand, static_cast<int>(i), m.send_id,
            "motor %zu: command q %.4f dq %.4f kp %.3f kd %.3f tau %.3f is not finite or outside the limits "
            "(q in [%.4f, %.4f], |dq| <= %.3f, |tau| <= %.3f)",
            i, c.q, c.dq, c.kp, c.kd, c.tau, m.min_rad, m.max_rad, m.max_velocity, m.max_torque);
      safe_stop();
      return false;
    }
  }
  std::array<bool, kMaxCanMotors> pending{};
  std::array<int64_t, kMaxCanMotors> tx{};
  std::array<BusFrame, kMaxCanMotors> frames;
  for (size_t i = 0; i < motor_count_; ++i) {
    MitPayload payload;
    encode_mit_command(*motor_config(i).model, to_motor(i, command.motors[i]), &payload);
    BusFrame& f = frames[i];
    f.fd = config_.bus.fd;
    f.frame.can_id = motor_config(i).send_id;
    f.frame.len = kMitPayloadBytes;
    if (f.fd) f.frame.flags = CANFD_BRS;
    std::memcpy(f.frame.data, payload.data(), payload.size());
    pending[i] = true;
  }
  // One batch for all motors: the round trip of each starts at this send.
  const int64_t start = monotonic_ns();
  const int64_t tx_time = realtime_ns();
  tx.fill(tx_time);
  size_t sent = 0;
  if (transport_->send_batch(frames.data(), motor_count_, &sent) != TxOutcome::kSent) {
    raise(BusFaultKind::kSendFailed, static_cast<int>(sent), frames[sent].frame.can_id, "motor %zu (id 0x%03X): %s",
          sent, frames[sent].frame.can_id, transport_->last_error());
    safe_stop();
    return false;
  }
  CanArmState next = last_;
  if (!collect(&pending, tx, start + config_.bus.reply_timeout_ns, true, &next)) {
    safe_stop();
    return false;
  }
  next.cycle_ns = monotonic_ns() - start;
  last_ = next;
  *state = next;
  return true;
}

void CanArm::drain_replies(int64_t deadline_ns) {
  // One answer per motor is expected; whatever they say no longer matters.
  BusFrame frame;
  for (size_t n = 0; n < motor_count_ && transport_->receive(&frame, deadline_ns) == RxOutcome::kFrame; ++n) {
  }
}

void CanArm::safe_stop() {
  if (stopped_) return;
  stopped_ = true;
  // Zero velocity first so a moving joint brakes on its damping, then disable.
  // Each as one batch; best effort: the stop goes on whatever one send does.
  std::array<BusFrame, kMaxCanMotors> frames;
  for (size_t i = 0; i < motor_count_; ++i) {
    const MotorConfig& m = motor_config(i);
    const MitCommand stop{(last_.motors[i].q - m.offset_rad) * m.direction, 0.0, 0.0, config_.bus.stop_kd, 0.0};
    MitPayload payload;
    encode_mit_command(*m.model, stop, &payload);
    BusFrame& f = frames[i];
    f.fd = config_.bus.fd;
    f.frame.can_id = m.send_id;
    f.frame.len = kMitPayloadBytes;
    if (f.fd) f.frame.flags = CANFD_BRS;
    std::memcpy(f.frame.data, payload.data(), payload.size());
  }
  send_all_best_effort(frames.data());
  drain_replies(monotonic_ns() + config_.bus.reply_timeout_ns);
  const MitPayload disable = encode_special(SpecialCommand::kDisable);
  for (size_t i = 0; i < motor_count_; ++i) std::memcpy(frames[i].frame.data, disable.data(), disable.size());
  send_all_best_effort(frames.data());
  drain_replies(monotonic_ns() + config_.bus.reply_timeout_ns);
}

void CanArm::send_all_best_effort(const BusFrame* frames) {
  // A frame that fails is skipped, not retried: the others must still go out.
  for (size_t first = 0; first < motor_count_;) {
    size_t sent = 0;
    if (transport_->send_batch(frames + first, motor_count_ - first, &sent) == TxOutcome::kSent) return;
    first += sent + 1;
  }
}

}  // namespace i2a::can
