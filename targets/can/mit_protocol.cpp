#include "targets/can/mit_protocol.h"

#include <algorithm>
#include <cmath>

namespace i2a::can {

uint32_t quantise(double x, double lo, double hi, int bits) {
  const double top = static_cast<double>((1u << bits) - 1u);
  const double c = std::clamp(x, lo, hi);
  // floor as the vendors do, but with a 1e-6-step tolerance: (u * span / top + lo)
  // can land a hair below u in double, and plain floor then gives u - 1 (the
  // exhaustive round-trip test finds such u at 16 and 12 bits).
  const double u = std::floor((c - lo) * top / (hi - lo) + 1e-6);
  return static_cast<uint32_t>(std::clamp(u, 0.0, top));
}

double dequantise(uint32_t u, double lo, double hi, int bits) {
  const double top = static_cast<double>((1u << bits) - 1u);
  return static_cast<double>(u) * (hi - lo) / top + lo;
}

MitPayload encode_special(SpecialCommand command) {
  return {0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, static_cast<uint8_t>(command)};
}

bool is_special_command(const uint8_t* d, size_t len, SpecialCommand* which) {
  if (len != kMitPayloadBytes) return false;
  for (size_t i = 0; i < 7; ++i) {
    if (d[i] != 0xFF) return false;
  }
  switch (d[7]) {
    case 0xFC: *which = SpecialCommand::kEnable; return true;
    case 0xFD: *which = SpecialCommand::kDisable; return true;
    case 0xFE: *which = SpecialCommand::kSetZero; return true;
    case 0xFB: *which = SpecialCommand::kClearError; return true;
    default: return false;
  }
}

bool encode_mit_command(const MotorModel& m, const MitCommand& c, MitPayload* out) {
  if (!std::isfinite(c.q) || !std::isfinite(c.dq) || !std::isfinite(c.kp) || !std::isfinite(c.kd) ||
      !std::isfinite(c.tau)) {
    return false;
  }
  const uint32_t p = quantise(c.q, -m.p_max, m.p_max, 16);
  const uint32_t v = quantise(c.dq, -m.v_max, m.v_max, 12);
  const uint32_t kp = quantise(c.kp, 0.0, m.kp_max, 12);
  const uint32_t kd = quantise(c.kd, 0.0, m.kd_max, 12);
  const uint32_t t = quantise(c.tau, -m.t_max, m.t_max, 12);
  MitPayload& d = *out;
  d[0] = static_cast<uint8_t>(p >> 8);
  d[1] = static_cast<uint8_t>(p & 0xFF);
  d[2] = static_cast<uint8_t>(v >> 4);
  d[3] = static_cast<uint8_t>(((v & 0xF) << 4) | (kp >> 8));
  d[4] = static_cast<uint8_t>(kp & 0xFF);
  d[5] = static_cast<uint8_t>(kd >> 4);
  d[6] = static_cast<uint8_t>(((kd & 0xF) << 4) | (t >> 8));
  d[7] = static_cast<uint8_t>(t & 0xFF);
  return true;
}

MitCommand decode_mit_command(const MotorModel& m, const uint8_t* d) {
  const uint32_t p = (static_cast<uint32_t>(d[0]) << 8) | d[1];
  const uint32_t v = (static_cast<uint32_t>(d[2]) << 4) | (d[3] >> 4);
  const uint32_t kp = (static_cast<uint32_t>(d[3] & 0xF) << 8) | d[4];
  const uint32_t kd = (static_cast<uint32_t>(d[5]) << 4) | (d[6] >> 4);
  const uint32_t t = (static_cast<uint32_t>(d[6] & 0xF) << 8) | d[7];
  MitCommand c;
  c.q = dequantise(p, -m.p_max, m.p_max, 16);
  c.dq = dequantise(v, -m.v_max, m.v_max, 12);
  c.kp = dequantise(kp, 0.0, m.kp_max, 12);
  c.kd = dequantise(kd, 0.0, m.kd_max, 12);
  c.tau = dequantise(t, -m.t_max, m.t_max, 12);
  return c;
}

uint8_t feedback_id_byte(MotorFamily family, uint32_t command_id) {
  return family == MotorFamily::kDamiao ? static_cast<uint8_t>(command_id & 0x0F)
                                        : static_cast<uint8_t>(command_id & 0xFF);
}

FeedbackDecode decode_feedback(const MotorModel& m, uint8_t expected_id, const uint8_t* d, size_t len,
                               MotorFeedback* out) {
  if (len != kMitPayloadBytes) return FeedbackDecode::kWrongLength;
  MotorFeedback f;
  if (m.family == MotorFamily::kDamiao) {
    f.motor_id = d[0] & 0x0F;
    f.state = d[0] >> 4;
    f.temp_mos_c = d[6];
    f.temp_rotor_c = d[7];
  } else {
    f.motor_id = d[0];
    f.state = d[7];
    f.temp_mos_c = static_cast<int8_t>(d[6]);
    f.temp_rotor_c = f.temp_mos_c;
  }
  if (f.motor_id != expected_id) {
    *out = f;  // id and state, for the caller's message
    return FeedbackDecode::kWrongMotorId;
  }
  const uint32_t p = (static_cast<uint32_t>(d[1]) << 8) | d[2];
  const uint32_t v = (static_cast<uint32_t>(d[3]) << 4) | (d[4] >> 4);
  const uint32_t t = (static_cast<uint32_t>(d[4] & 0xF) << 8) | d[5];
  f.q = dequantise(p, -m.p_max, m.p_max, 16);
  f.dq = dequantise(v, -m.v_max, m.v_max, 12);
  f.tau = dequantise(t, -m.t_max, m.t_max, 12);
  *out = f;
  return FeedbackDecode::kOk;
}

MitPayload encode_feedback(const MotorModel& m, const MotorFeedback& f) {
  const uint32_t p = quantise(f.q, -m.p_max, m.p_max, 16);
  const uint32_t v = quantise(f.dq, -m.v_max, m.v_max, 12);
  const uint32_t t = quantise(f.tau, -m.t_max, m.t_max, 12);
  MitPayload d{};
  if (m.family == MotorFamily::kDamiao) {
    d[0] = static_cast<uint8_t>((f.motor_id & 0x0F) | (f.state << 4));
    d[6] = static_cast<uint8_t>(std::clamp<int>(f.temp_mos_c, 0, 255));
    d[7] = static_cast<uint8_t>(std::clamp<int>(f.temp_rotor_c, 0, 255));
  } else {
    d[0] = f.motor_id;
    d[6] = static_cast<uint8_t>(static_cast<int8_t>(std::clamp<int>(f.temp_mos_c, -128, 127)));
    d[7] = f.state;
  }
  d[1] = static_cast<uint8_t>(p >> 8);
  d[2] = static_cast<uint8_t>(p & 0xFF);
  d[3] = static_cast<uint8_t>(v >> 4);
  d[4] = static_cast<uint8_t>(((v & 0xF) << 4) | (t >> 8));
  d[5] = static_cast<uint8_t>(t & 0xFF);
  return d;
}

bool is_enabled_state(MotorFamily family, uint8_t state) {
  return family == MotorFamily::kDamiao ? state == 0x1 : state == 0x0;
}

bool is_fault_state(MotorFamily family, uint8_t state) {
  if (family == MotorFamily::kDamiao) return state > 0x1;
  return state != 0x0;
}

const char* state_name(MotorFamily family, uint8_t state) {
  if (family == MotorFamily::kDamiao) {
    switch (state) {
      case 0x0: return "disabled";
      case 0x1: return "enabled";
      case 0x8: return "over-voltage";
      case 0x9: return "under-voltage";
      case 0xA: return "over-current";
      case 0xB: return "MOS over-temperature";
      case 0xC: return "rotor over-temperature";
      case 0xD: return "communication lost";
      case 0xE: return "overload";
      default: return "unassigned state code";
    }
  }
  switch (state) {
    case 0: return "no fault";
    case 1: return "motor over-temperature";
    case 2: return "over-current";
    case 3: return "over-voltage";
    case 4: return "under-voltage";
    case 5: return "encoder fault";
    case 6: return "MOSFET over-temperature";
    case 7: return "motor stall";
    default: return "unassigned error code";
  }
}

}  // namespace i2a::can
