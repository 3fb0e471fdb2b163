// The CAN arm against simulated motors over the socketpair bus: enabling,
// tracking a trajectory (directions and offsets applied), round-trip times,
// and every bad bus condition of issue 12 ending in the safe stop: each
// motor's last two frames are a zero-velocity MIT command (kp 0, kd stop_kd,
// |dq| within one quantisation step of 0) and then the disable frame.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "targets/can/can_arm.h"
#include "tests/targets/can/sim_bus.h"

namespace i2a::can {
namespace {

using testing::openarm_config;
using testing::SimBus;

CanArmCommand hold(const ArmConfig& c, const CanArmState& s) {
  CanArmCommand cmd;
  for (size_t i = 0; i < s.motor_count; ++i) {
    const MotorConfig& m = i < c.joint_count ? c.joints[i].motor : c.gripper.motor;
    cmd.motors[i] = MitCommand{std::clamp(s.motors[i].q, m.min_rad, m.max_rad), 0.0, m.kp, m.kd, 0.0};
  }
  return cmd;
}

void expect_safe_stop(const ArmConfig& c, const SimulatedMotors& sim) {
  for (size_t i = 0; i < sim.motor_count(); ++i) {
    const SimMotor& m = sim.motor(i);
    const MotorModel& model = *(i < c.joint_count ? c.joints[i].motor.model : c.gripper.motor.model);
    EXPECT_EQ(m.last_kinds[0], ReceivedKind::kDisable) << "motor " << i;
    EXPECT_EQ(m.last_kinds[1], ReceivedKind::kMit) << "motor " << i;
    EXPECT_EQ(m.last_mit.kp, 0.0) << "motor " << i;
    EXPECT_LE(std::fabs(m.last_mit.dq), 2 * model.v_max / 4095.0) << "motor " << i;
    EXPECT_NEAR(m.last_mit.kd, c.bus.stop_kd, model.kd_max / 4095.0) << "motor " << i;
    EXPECT_LE(std::fabs(m.last_mit.tau), 2 * model.t_max / 4095.0) << "motor " << i;
    EXPECT_FALSE(m.enabled) << "motor " << i;
  }
}

TEST(CanArm, EnablesTracksAndDisables) {
  const ArmConfig c = openarm_config();
  SimBus bus(c);
  CanArm arm(c, bus.host());
  ASSERT_EQ(arm.motor_count(), 8u);
  CanArmState s;
  ASSERT_TRUE(arm.enable(&s).is_ok()) << arm.fault().message.data();
  std::array<double, kMaxCanMotors> centre{};
  for (size_t i = 0; i < 8; ++i) {
    const MotorConfig& m = i < 7 ? c.joints[i].motor : c.gripper.motor;
    centre[i] = std::clamp(s.motors[i].q, m.min_rad + 0.2, m.max_rad - 0.2);
  }
  double worst = 0.0;
  const int ticks = 2000;
  for (int t = 0; t < ticks; ++t) {
    CanArmCommand cmd;
    const double w = 2 * M_PI * 1.0;
    for (size_t i = 0; i < 8; ++i) {
      const MotorConfig& m = i < 7 ? c.joints[i].motor : c.gripper.motor;
      const double amp = i < 7 ? 0.2 : 0.0;
      cmd.motors[i] = MitCommand{centre[i] + amp * std::sin(w * t * 1e-3), amp * w * std::cos(w * t * 1e-3), m.kp, m.kd, 0.0};
    }
    ASSERT_TRUE(arm.cycle(cmd, &s)) << "tick " << t << ": " << arm.fault().message.data();
    if (t > 200) {
      for (size_t i = 0; i < 7; ++i) worst = std::max(worst, std::fabs(s.motors[i].q - cmd.motors[i].q));
    }
    for (size_t i = 0; i < 8; ++i) {
      ASSERT_GT(s.motors[i].rx_time_ns, 0);
      ASSERT_GE(s.motors[i].round_trip_ns, 0);
    }
  }
  // The feedback lags the command by one tick (1.26 rad/s * 1 ms) plus the PD error.
  EXPECT_LT(worst, 0.03);
  arm.disable();
  EXPECT_TRUE(arm.stopped());
  EXPECT_EQ(arm.fault().kind, BusFaultKind::kNone);
  const SimulatedMotors& sim = bus.finish();
  expect_safe_stop(c, sim);
  // Joint 4 runs with direction -1: the motor turned the other way.
  EXPECT_NEAR(sim.motor(3).q, -s.motors[3].q, 0.05);
  EXPECT_EQ(sim.motor(0).mit_commands, static_cast<uint32_t>(ticks + 1));
  EXPECT_FALSE(arm.cycle(hold(c, s), &s));  // stopped stays stopped
}

struct FaultCase {
  SimFaultKind sim;
  BusFaultKind expected;
  int motor;            // -1: the fault is the bus's
  const char* message;  // fragment of the fault message
};

class CanArmFault : public ::testing::TestWithParam<FaultCase> {};

TEST_P(CanArmFault, EndsInSafeStop) {
  const FaultCase fc = GetParam();
  ArmConfig c = openarm_config();
  if (fc.sim == SimFaultKind::kSilent) c.bus.reply_timeout_ns = 50000000;
  SimFault f;
  f.kind = fc.sim;
  f.motor = 3;
  f.after_commands = 25;
  SimBus bus(c, f);
  CanArm arm(c, bus.host());
  CanArmState s;
  ASSERT_TRUE(arm.enable(&s).is_ok()) << arm.fault().message.data();
  int ok_cycles = 0;
  while (ok_cycles < 1000 && arm.cycle(hold(c, s), &s)) ++ok_cycles;
  EXPECT_EQ(ok_cycles, 25) << "the fault must stop the arm on the cycle it appears";
  EXPECT_TRUE(arm.stopped());
  EXPECT_EQ(arm.fault().kind, fc.expected) << arm.fault().message.data();
  if (fc.motor >= 0) {
    EXPECT_EQ(arm.fault().motor, fc.motor);
  }
  EXPECT_NE(std::string(arm.fault().message.data()).find(fc.message), std::string::npos) << arm.fault().message.data();
  expect_safe_stop(c, bus.finish());
}

INSTANTIATE_TEST_SUITE_P(
    BadBus, CanArmFault,
    ::testing::Values(
        FaultCase{SimFaultKind::kSilent, BusFaultKind::kMotorTimeout, 3, "did not answer within 50000 us"},
        FaultCase{SimFaultKind::kErrorState, BusFaultKind::kMotorError, 3, "reports state 0xA (over-current)"},
        FaultCase{SimFaultKind::kDisabledState, BusFaultKind::kMotorDisabled, 3, "expected enabled"},
        FaultCase{SimFaultKind::kWrongDlc, BusFaultKind::kWrongDlc, 3, "feedback of 6 bytes, expected 8"},
        FaultCase{SimFaultKind::kWrongIdByte, BusFaultKind::kMalformedFrame, 3, "D0 names motor 5, expected 4"},
        FaultCase{SimFaultKind::kOutOfRange, BusFaultKind::kFeedbackOutOfRange, 3, "outside the limits"},
        FaultCase{SimFaultKind::kJump, BusFaultKind::kFeedbackJump, 3, "position jumped"},
        FaultCase{SimFaultKind::kOverTemperature, BusFaultKind::kFeedbackOutOfRange, 3, "temperature 110 C above 80 C"},
        FaultCase{SimFaultKind::kErrorFrame, BusFaultKind::kErrorFrame, -1, "error class 0x00000004"},
        FaultCase{SimFaultKind::kBusOff, BusFaultKind::kBusOff, -1, "bus-off"},
        FaultCase{SimFaultKind::kUnknownFrame, BusFaultKind::kUnknownFrame, -1, "frame id 0x5A5 belongs to no motor"}),
    [](const ::testing::TestParamInfo<FaultCase>& param_info) {
      std::string n = sim_fault_kind_name(param_info.param.sim);
      std::string out;
      bool up = true;
      for (char ch : n) {
        if (ch == '_') {
          up = true;
          continue;
        }
        out += up ? static_cast<char>(std::toupper(static_cast<unsigned char>(ch))) : ch;
        up = false;
      }
      return out;
    });

TEST(CanArm, BadCommandsStopSafely) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int variant = 0; variant < 4; ++variant) {
    const ArmConfig c = openarm_config();
    SimBus bus(c);
    CanArm arm(c, bus.host());
    CanArmState s;
    ASSERT_TRUE(arm.enable(&s).is_ok());
    ASSERT_TRUE(arm.cycle(hold(c, s), &s));
    CanArmCommand cmd = hold(c, s);
    if (variant == 0) cmd.motors[2].q = nan;
    if (variant == 1) cmd.motors[2].q = c.joints[2].motor.max_rad + 0.01;
    if (variant == 2) cmd.motors[2].dq = c.joints[2].motor.max_velocity * 1.01;
    if (variant == 3) cmd.motors[2].kp = -1.0;
    EXPECT_FALSE(arm.cycle(cmd, &s)) << variant;
    EXPECT_EQ(arm.fault().kind, BusFaultKind::kBadCommand) << variant;
    EXPECT_EQ(arm.fault().motor, 2);
    const SimulatedMotors& sim = bus.finish();
    expect_safe_stop(c, sim);
    EXPECT_EQ(sim.motor(2).mit_commands, 2u) << "the bad command never reached the bus";
  }
}

// A transport whose send queue fills after `limit` frames (a bus no node acknowledges).
class FillingTransport final : public CanTransport {
 public:
  FillingTransport(CanTransport* inner, int limit) : inner_(inner), limit_(limit) {}
  TxOutcome send(const BusFrame& f) override { return sent_++ < limit_ ? inner_->send(f) : TxOutcome::kBusy; }
  RxOutcome receive(BusFrame* f, int64_t deadline) override { return inner_->receive(f, deadline); }
  const char* last_error() const override { return "send queue full (test)"; }
  bool fd_enabled() const override { return inner_->fd_enabled(); }

 private:
  CanTransport* inner_;
  int limit_, sent_ = 0;
};

TEST(CanArm, FullSendQueueStops) {
  const ArmConfig c = openarm_config();
  SimBus bus(c);
  FillingTransport filling(bus.host(), 8 + 8 * 10 + 3);
  CanArm arm(c, &filling);
  CanArmState s;
  ASSERT_TRUE(arm.enable(&s).is_ok());
  int ok = 0;
  while (ok < 100 && arm.cycle(hold(c, s), &s)) ++ok;
  EXPECT_EQ(ok, 10);
  EXPECT_EQ(arm.fault().kind, BusFaultKind::kSendFailed);
  EXPECT_EQ(arm.fault().motor, 3);
  EXPECT_NE(std::string(arm.fault().message.data()).find("send queue full"), std::string::npos);
}

TEST(CanArm, ClosedBusIsATransportError) {
  const ArmConfig c = openarm_config();
  auto pair = SocketpairTransport::create(c.bus.fd);
  ASSERT_TRUE(pair.is_ok());
  CanArm arm(c, pair->host.get());
  pair->motors.reset();  // the other end is gone
  CanArmState s;
  const Status st = arm.enable(&s);
  ASSERT_FALSE(st.is_ok());
  EXPECT_TRUE(arm.fault().kind == BusFaultKind::kSendFailed || arm.fault().kind == BusFaultKind::kTransportError)
      << arm.fault().message.data();
  EXPECT_NE(st.message().find("enable failed"), std::string::npos) << st.message();
}

TEST(CanArm, CubeMarsArm) {
  const char* text =
      "format = i2a-can-arm 1\n[arm]\nname = ak-pair\n[bus]\ninterface = vcan0\nreply_timeout_us = 100000\n"
      "[joint 1]\nmodel = AK80-9\nsend_id = 0x21\nrecv_id = 0x00\nmin_rad = -2\nmax_rad = 2\nkp = 30\nkd = 1\n"
      "[joint 2]\nmodel = AK10-9\nsend_id = 0x22\nrecv_id = 0x01\nmin_rad = -2\nmax_rad = 2\nkp = 30\nkd = 1\n";
  auto cfg = parse_arm_config(text, "ak.conf");
  ASSERT_TRUE(cfg.is_ok()) << cfg.status().message();
  ArmConfig c = cfg.value();
  c.bus.reply_timeout_ns = 200000000;
  SimFault f;
  f.kind = SimFaultKind::kErrorState;
  f.motor = 1;
  f.after_commands = 50;
  f.code = 7;
  SimBus bus(c, f);
  CanArm arm(c, bus.host());
  CanArmState s;
  ASSERT_TRUE(arm.enable(&s).is_ok()) << arm.fault().message.data();
  int ok = 0;
  CanArmCommand cmd;
  while (ok < 500) {
    for (size_t i = 0; i < 2; ++i) cmd.motors[i] = MitCommand{0.5, 0.0, 30.0, 1.0, 0.0};
    if (!arm.cycle(cmd, &s)) break;
    ++ok;
  }
  EXPECT_EQ(ok, 50);
  EXPECT_NEAR(s.motors[0].q, 0.5, 0.3);  // on its way from 0 to 0.5
  EXPECT_EQ(arm.fault().kind, BusFaultKind::kMotorError);
  EXPECT_NE(std::string(arm.fault().message.data()).find("reports state 0x7 (motor stall)"), std::string::npos)
      << arm.fault().message.data();
  expect_safe_stop(c, bus.finish());
}

}  // namespace
}  // namespace i2a::can
