// MIT frame codec: hand-computed frames (the DaMiao all-zero command
// 7F FF 7F F0 00 00 07 FF that the vendor's examples send), exhaustive
// integer -> value -> integer round trips at 16 and 12 bits for every model,
// value -> integer -> value within one step, clamping at and beyond the range
// edges, NaN refusal, and the feedback layouts of both families.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "targets/can/mit_protocol.h"

namespace i2a::can {
namespace {

const MotorModel& model(const char* name) {
  const MotorModel* m = find_motor_model(name);
  EXPECT_NE(m, nullptr) << name;
  return *m;
}

std::string hex(const MitPayload& p) {
  std::string s;
  char b[4];
  for (uint8_t v : p) {
    std::snprintf(b, sizeof(b), "%02X ", v);
    s += b;
  }
  s.pop_back();
  return s;
}

TEST(CanMitProtocol, SpecialFrames) {
  EXPECT_EQ(hex(encode_special(SpecialCommand::kEnable)), "FF FF FF FF FF FF FF FC");
  EXPECT_EQ(hex(encode_special(SpecialCommand::kDisable)), "FF FF FF FF FF FF FF FD");
  EXPECT_EQ(hex(encode_special(SpecialCommand::kSetZero)), "FF FF FF FF FF FF FF FE");
  EXPECT_EQ(hex(encode_special(SpecialCommand::kClearError)), "FF FF FF FF FF FF FF FB");
  SpecialCommand c;
  const MitPayload e = encode_special(SpecialCommand::kDisable);
  ASSERT_TRUE(is_special_command(e.data(), 8, &c));
  EXPECT_EQ(c, SpecialCommand::kDisable);
  EXPECT_FALSE(is_special_command(e.data(), 7, &c));
  MitPayload almost = e;
  almost[3] = 0xFE;
  EXPECT_FALSE(is_special_command(almost.data(), 8, &c));
  almost = e;
  almost[7] = 0xFA;
  EXPECT_FALSE(is_special_command(almost.data(), 8, &c));
}

TEST(CanMitProtocol, HandComputedCommands) {
  MitPayload p;
  // DM4310 (12.5, 30, 10): all zero -> p 32767, v 2047, kp 0, kd 0, t 2047.
  ASSERT_TRUE(encode_mit_command(model("DM4310"), MitCommand{0, 0, 0, 0, 0}, &p));
  EXPECT_EQ(hex(p), "7F FF 7F F0 00 00 07 FF");
  // Range edges: p 65535, v 0, kp 4095, kd 4095, t 4095.
  ASSERT_TRUE(encode_mit_command(model("DM4310"), MitCommand{12.5, -30, 500, 5, 10}, &p));
  EXPECT_EQ(hex(p), "FF FF 00 0F FF FF FF FF");
  ASSERT_TRUE(encode_mit_command(model("DM4310"), MitCommand{-12.5, 30, 0, 0, -10}, &p));
  EXPECT_EQ(hex(p), "00 00 FF F0 00 00 00 00");
  // DM8009 (12.5, 45, 54): q 1 -> floor(13.5 * 65535 / 25) = 35388 = 0x8A3C;
  // dq 2 -> floor(47 * 4095 / 90) = 2138 = 0x85A; kp 50 -> 409 = 0x199;
  // kd 1 -> 819 = 0x333; tau -5 -> floor(49 * 4095 / 108) = 1857 = 0x741.
  ASSERT_TRUE(encode_mit_command(model("DM8009"), MitCommand{1.0, 2.0, 50.0, 1.0, -5.0}, &p));
  EXPECT_EQ(hex(p), "8A 3C 85 A1 99 33 37 41");
  // Published DM4310 MIT examples (pure damping, stronger damping, velocity damping).
  ASSERT_TRUE(encode_mit_command(model("DM4310"), MitCommand{0, 0, 0, 1.0, 0}, &p));
  EXPECT_EQ(hex(p), "7F FF 7F F0 00 33 37 FF");
  ASSERT_TRUE(encode_mit_command(model("DM4310"), MitCommand{0, 0, 0, 2.0, 0}, &p));
  EXPECT_EQ(hex(p), "7F FF 7F F0 00 66 67 FF");
  ASSERT_TRUE(encode_mit_command(model("DM4310"), MitCommand{0, 1.0, 0, 1.0, 0}, &p));
  EXPECT_EQ(hex(p), "7F FF 84 30 00 33 37 FF");
  // AK80-9 (12.5, 50, 18), same packing: dq 0 -> 2047, tau 0 -> 2047.
  ASSERT_TRUE(encode_mit_command(model("AK80-9"), MitCommand{0, 0, 0, 0, 0}, &p));
  EXPECT_EQ(hex(p), "7F FF 7F F0 00 00 07 FF");
}

TEST(CanMitProtocol, ClampsBeyondTheRangeAndRefusesNonFinite) {
  MitPayload a, b;
  ASSERT_TRUE(encode_mit_command(model("DM4340"), MitCommand{100, -1e9, 1e4, 99, 1e6}, &a));
  ASSERT_TRUE(encode_mit_command(model("DM4340"), MitCommand{12.5, -10, 500, 5, 28}, &b));
  EXPECT_EQ(hex(a), hex(b));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  MitPayload untouched{};
  untouched.fill(0x5A);
  for (int field = 0; field < 5; ++field) {
    for (double bad : {nan, inf, -inf}) {
      MitCommand c{0.1, 0.1, 1, 0.1, 0.1};
      double* f[] = {&c.q, &c.dq, &c.kp, &c.kd, &c.tau};
      *f[field] = bad;
      MitPayload p = untouched;
      EXPECT_FALSE(encode_mit_command(model("DM4310"), c, &p)) << "field " << field;
      EXPECT_EQ(p, untouched);
    }
  }
}

// Every integer of every width and range survives dequantise -> quantise.
TEST(CanMitProtocol, ExhaustiveIntegerRoundTrip) {
  for (const MotorModel& m : motor_models()) {
    struct Range {
      double lo, hi;
      int bits;
    };
    const Range ranges[] = {{-m.p_max, m.p_max, 16}, {-m.v_max, m.v_max, 12}, {-m.t_max, m.t_max, 12},
                            {0.0, m.kp_max, 12},     {0.0, m.kd_max, 12}};
    for (const Range& r : ranges) {
      const uint32_t top = (1u << r.bits) - 1u;
      for (uint32_t u = 0; u <= top; ++u) {
        const double x = dequantise(u, r.lo, r.hi, r.bits);
        ASSERT_EQ(quantise(x, r.lo, r.hi, r.bits), u) << m.name << " bits " << r.bits << " [" << r.lo << ", " << r.hi
                                                      << "] u " << u << " x " << x;
      }
      EXPECT_EQ(dequantise(0, r.lo, r.hi, r.bits), r.lo);
      EXPECT_EQ(dequantise(top, r.lo, r.hi, r.bits), r.hi);
    }
  }
}

// Values map to within one step below (floor), at the edges exactly.
TEST(CanMitProtocol, ValueRoundTripWithinOneStep) {
  for (const MotorModel& m : motor_models()) {
    const double step_p = 2 * m.p_max / 65535.0, step_v = 2 * m.v_max / 4095.0, step_t = 2 * m.t_max / 4095.0;
    for (int k = 0; k <= 2000; ++k) {
      const double f = -1.0 + k / 1000.0;  // -1 .. 1
      MitCommand c{f * m.p_max, f * m.v_max, (f + 1) / 2 * m.kp_max, (f + 1) / 2 * m.kd_max, f * m.t_max};
      MitPayload p;
      ASSERT_TRUE(encode_mit_command(m, c, &p));
      const MitCommand d = decode_mit_command(m, p.data());
      ASSERT_LE(d.q, c.q + 1e-12);
      ASSERT_GT(d.q, c.q - step_p - 1e-12) << m.name << " f " << f;
      ASSERT_LE(d.dq, c.dq + 1e-12);
      ASSERT_GT(d.dq, c.dq - step_v - 1e-12);
      ASSERT_LE(d.tau, c.tau + 1e-12);
      ASSERT_GT(d.tau, c.tau - step_t - 1e-12);
      ASSERT_NEAR(d.kp, c.kp, m.kp_max / 4095.0 + 1e-12);
      ASSERT_NEAR(d.kd, c.kd, m.kd_max / 4095.0 + 1e-12);
    }
    MitPayload p;
    ASSERT_TRUE(encode_mit_command(m, MitCommand{m.p_max, m.v_max, m.kp_max, m.kd_max, m.t_max}, &p));
    const MitCommand top = decode_mit_command(m, p.data());
    EXPECT_EQ(top.q, m.p_max);
    EXPECT_EQ(top.dq, m.v_max);
    EXPECT_EQ(top.kp, m.kp_max);
    EXPECT_EQ(top.kd, m.kd_max);
    EXPECT_EQ(top.tau, m.t_max);
    ASSERT_TRUE(encode_mit_command(m, MitCommand{-m.p_max, -m.v_max, 0, 0, -m.t_max}, &p));
    const MitCommand bottom = decode_mit_command(m, p.data());
    EXPECT_EQ(bottom.q, -m.p_max);
    EXPECT_EQ(bottom.dq, -m.v_max);
    EXPECT_EQ(bottom.tau, -m.t_max);
  }
}

TEST(CanMitProtocol, DamiaoFeedbackHandComputed) {
  // Motor 1 enabled (D0 = 0x11); p 0x8000, v 0x800, t 0x800; MOS 30 C, rotor 40 C.
  const uint8_t d[8] = {0x11, 0x80, 0x00, 0x80, 0x08, 0x00, 0x1E, 0x28};
  MotorFeedback f;
  ASSERT_EQ(decode_feedback(model("DM4310"), 1, d, 8, &f), FeedbackDecode::kOk);
  EXPECT_EQ(f.motor_id, 1);
  EXPECT_EQ(f.state, 1);
  EXPECT_DOUBLE_EQ(f.q, 32768.0 * 25.0 / 65535.0 - 12.5);
  EXPECT_DOUBLE_EQ(f.dq, 2048.0 * 60.0 / 4095.0 - 30.0);
  EXPECT_DOUBLE_EQ(f.tau, 2048.0 * 20.0 / 4095.0 - 10.0);
  EXPECT_EQ(f.temp_mos_c, 30);
  EXPECT_EQ(f.temp_rotor_c, 40);
  EXPECT_FALSE(is_fault_state(MotorFamily::kDamiao, f.state));
  EXPECT_TRUE(is_enabled_state(MotorFamily::kDamiao, f.state));
  EXPECT_EQ(decode_feedback(model("DM4310"), 2, d, 8, &f), FeedbackDecode::kWrongMotorId);
  EXPECT_EQ(decode_feedback(model("DM4310"), 1, d, 7, &f), FeedbackDecode::kWrongLength);
  // Over-current: state 0xA in the high nibble.
  const uint8_t e[8] = {0xA3, 0x7F, 0xFF, 0x7F, 0xF7, 0xFF, 0x20, 0x20};
  ASSERT_EQ(decode_feedback(model("DM4310"), 3, e, 8, &f), FeedbackDecode::kOk);
  EXPECT_EQ(f.state, 0xA);
  EXPECT_TRUE(is_fault_state(MotorFamily::kDamiao, f.state));
  EXPECT_STREQ(state_name(MotorFamily::kDamiao, f.state), "over-current");
  for (uint8_t s = 2; s < 8; ++s) EXPECT_TRUE(is_fault_state(MotorFamily::kDamiao, s)) << int(s);
}

TEST(CanMitProtocol, CubeMarsFeedbackHandComputed) {
  // Motor id 0x21, p 0xFFFF (+12.5), v 0x000 (-50), t 0xFFF (+18), 45 C, error 0.
  const uint8_t d[8] = {0x21, 0xFF, 0xFF, 0x00, 0x0F, 0xFF, 45, 0};
  MotorFeedback f;
  ASSERT_EQ(decode_feedback(model("AK80-9"), 0x21, d, 8, &f), FeedbackDecode::kOk);
  EXPECT_EQ(f.q, 12.5);
  EXPECT_EQ(f.dq, -50.0);
  EXPECT_EQ(f.tau, 18.0);
  EXPECT_EQ(f.temp_mos_c, 45);
  EXPECT_FALSE(is_fault_state(MotorFamily::kCubeMars, f.state));
  const uint8_t cold[8] = {0x21, 0, 0, 0, 0, 0, 0xEC, 7};  // -20 C, stall
  ASSERT_EQ(decode_feedback(model("AK80-9"), 0x21, cold, 8, &f), FeedbackDecode::kOk);
  EXPECT_EQ(f.temp_mos_c, -20);
  EXPECT_EQ(f.state, 7);
  EXPECT_TRUE(is_fault_state(MotorFamily::kCubeMars, f.state));
  EXPECT_STREQ(state_name(MotorFamily::kCubeMars, 7), "motor stall");
}

// encode_feedback is the inverse of decode_feedback on every 16-bit position.
TEST(CanMitProtocol, FeedbackEncodeDecodeExhaustivePositions) {
  for (const char* name : {"DM4310", "DM8009", "AK10-9"}) {
    const MotorModel& m = model(name);
    const uint8_t id = feedback_id_byte(m.family, 0x05);
    for (uint32_t u = 0; u <= 0xFFFF; ++u) {
      MotorFeedback in;
      in.motor_id = id;
      in.state = m.family == MotorFamily::kDamiao ? 1 : 0;
      in.q = dequantise(u, -m.p_max, m.p_max, 16);
      in.dq = dequantise(u & 0xFFF, -m.v_max, m.v_max, 12);
      in.tau = dequantise((u >> 4) & 0xFFF, -m.t_max, m.t_max, 12);
      in.temp_mos_c = static_cast<int16_t>(u % 100);
      in.temp_rotor_c = m.family == MotorFamily::kDamiao ? static_cast<int16_t>(u % 90) : in.temp_mos_c;
      const MitPayload p = encode_feedback(m, in);
      MotorFeedback out;
      ASSERT_EQ(decode_feedback(m, id, p.data(), 8, &out), FeedbackDecode::kOk);
      ASSERT_EQ(out.q, in.q);
      ASSERT_EQ(out.dq, in.dq);
      ASSERT_EQ(out.tau, in.tau);
      ASSERT_EQ(out.temp_mos_c, in.temp_mos_c);
      ASSERT_EQ(out.temp_rotor_c, in.temp_rotor_c);
    }
  }
}

}  // namespace
}  // namespace i2a::can
