// The CAN target on a real kernel CAN stack: run inside the test VM
// (tools/vm/run-can-vm-test.sh) on vcan0 (MTU 72) and vcan1 (MTU 16), or on
// any host with those interfaces. Skips when the kernel has no PF_CAN.
//
// 1. The SocketCAN layer: classic and FD frames between two raw sockets,
//    kernel filters, error frames through the error mask, receive times,
//    the MTU check for FD, libsocketcan's view of a virtual interface.
// 2. The arm against the i2a-can-sim-motors process (path in
//    I2A_SIM_MOTORS, config in I2A_ARM_CONFIG): a few seconds at 1 kHz with
//    round-trip and tick latencies printed, then every bad-bus case, whose
//    safe stop a third socket on the bus watches.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <linux/can/error.h>
#include <signal.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <thread>

#include "control/chunk_planner.h"
#include "control/control_loop.h"
#include "control/monotonic_pacer.h"
#include "targets/can/arm_bus.h"
#include "targets/can/can_arm.h"
#include "targets/can/can_robot_target.h"
#include "targets/can/socketpair_transport.h"
#include "tests/targets/can/sim_motors_process.h"
#include "targets/can/interface_state.h"
#include "targets/can/simulated_motors.h"
#include "targets/can/socketcan_transport.h"

namespace i2a::can {
namespace {

#define SKIP_WITHOUT_CAN()                                                                            \
  do {                                                                                                \
    if (!kernel_has_can_raw()) GTEST_SKIP() << "this kernel has no PF_CAN (run inside the test VM)"; \
  } while (0)

std::unique_ptr<SocketCanTransport> open_bus(const char* name, bool fd, ReceiveFilters filters) {
  SocketCanOptions o;
  o.interface = name;
  o.fd = fd;
  o.filters = filters;
  auto t = SocketCanTransport::open(o);
  EXPECT_TRUE(t.is_ok()) << t.status().message();
  return t.is_ok() ? std::move(t.value()) : nullptr;
}

BusFrame data_frame(canid_t id, uint8_t len, bool fd) {
  BusFrame f;
  f.fd = fd;
  f.frame.can_id = id;
  f.frame.len = len;
  if (fd) f.frame.flags = CANFD_BRS;
  for (uint8_t i = 0; i < len; ++i) f.frame.data[i] = static_cast<uint8_t>(i * 3 + 1);
  return f;
}

TEST(CanVcan, ClassicAndFdFramesBetweenSockets) {
  SKIP_WITHOUT_CAN();
  auto a = open_bus("vcan0", true, ReceiveFilters::accept_all());
  auto b = open_bus("vcan0", true, ReceiveFilters::accept_all());
  ASSERT_TRUE(a && b);
  ASSERT_EQ(a->send(data_frame(0x101, 8, false)), TxOutcome::kSent) << a->last_error();
  ASSERT_EQ(a->send(data_frame(0x102, 64, true)), TxOutcome::kSent) << a->last_error();
  BusFrame got;
  const int64_t before = realtime_ns();
  ASSERT_EQ(b->receive(&got, monotonic_ns() + 500000000), RxOutcome::kFrame) << b->last_error();
  EXPECT_FALSE(got.fd);
  EXPECT_EQ(got.frame.can_id, 0x101u);
  EXPECT_EQ(got.frame.len, 8);
  EXPECT_EQ(got.frame.data[7], 22);
  EXPECT_GT(got.rx_time_ns, before - 1000000000);
  EXPECT_LE(got.rx_time_ns, realtime_ns());
  ASSERT_EQ(b->receive(&got, monotonic_ns() + 500000000), RxOutcome::kFrame);
  EXPECT_TRUE(got.fd);
  EXPECT_EQ(got.frame.len, 64);
  EXPECT_EQ(got.frame.data[63], static_cast<uint8_t>(63 * 3 + 1));
  // The sender does not hear itself (CAN_RAW_RECV_OWN_MSGS off).
  EXPECT_EQ(a->receive(&got, monotonic_ns() + 2000000), RxOutcome::kTimeout);
}

TEST(CanVcan, KernelFiltersAndErrorMask) {
  SKIP_WITHOUT_CAN();
  ReceiveFilters only;
  only.add_exact_standard_id(0x15);
  only.error_mask = CAN_ERR_BUSOFF;
  auto rx = open_bus("vcan0", false, only);
  auto tx = open_bus("vcan0", false, ReceiveFilters::accept_all());
  ASSERT_TRUE(rx && tx);
  BusFrame crtl = data_frame(CAN_ERR_FLAG | CAN_ERR_CRTL, CAN_ERR_DLC, false);
  BusFrame busoff = data_frame(CAN_ERR_FLAG | CAN_ERR_BUSOFF, CAN_ERR_DLC, false);
  for (const BusFrame& f : {data_frame(0x14, 8, false), crtl, data_frame(0x15 | CAN_EFF_FLAG, 8, false), busoff,
                            data_frame(0x15, 8, false)}) {
    ASSERT_EQ(tx->send(f), TxOutcome::kSent) << tx->last_error();
  }
  BusFrame got;
  ASSERT_EQ(rx->receive(&got, monotonic_ns() + 500000000), RxOutcome::kFrame);
  EXPECT_EQ(got.frame.can_id, CAN_ERR_FLAG | CAN_ERR_BUSOFF);
  ASSERT_EQ(rx->receive(&got, monotonic_ns() + 500000000), RxOutcome::kFrame);
  EXPECT_EQ(got.frame.can_id, 0x15u);
  EXPECT_EQ(rx->receive(&got, monotonic_ns() + 5000000), RxOutcome::kTimeout);
}

TEST(CanVcan, OpenErrorsNameTheProblem) {
  SKIP_WITHOUT_CAN();
  SocketCanOptions o;
  o.interface = "vcan1";  // MTU 16
  o.fd = true;
  auto t = SocketCanTransport::open(o);
  ASSERT_FALSE(t.is_ok());
  EXPECT_NE(t.status().message().find("CAN FD requested but the MTU is 16, expected 72"), std::string::npos)
      << t.status().message();
  o.interface = "nosuch0";
  o.fd = false;
  t = SocketCanTransport::open(o);
  ASSERT_FALSE(t.is_ok());
  EXPECT_NE(t.status().message().find("'nosuch0': no such interface"), std::string::npos) << t.status().message();
  auto classic = open_bus("vcan1", false, ReceiveFilters::accept_all());
  ASSERT_TRUE(classic);
  EXPECT_EQ(classic->send(data_frame(0x1, 8, true)), TxOutcome::kError);
}

TEST(CanVcan, InterfaceStateOfAVirtualLink) {
  SKIP_WITHOUT_CAN();
  auto s = read_interface_state("vcan0");
  ASSERT_TRUE(s.is_ok()) << s.status().message();
  EXPECT_FALSE(s->has_controller);
  EXPECT_TRUE(check_interface_ready("vcan0", 1000000).is_ok());
  EXPECT_FALSE(read_interface_state("nosuch0").is_ok());
  ArmConfig c;
  c.bus.interface = "nosuch0";
  auto bus = open_arm_bus(c);
  ASSERT_FALSE(bus.is_ok());
  EXPECT_NE(bus.status().message().find("CAN interface 'nosuch0': no such interface"), std::string::npos)
      << bus.status().message();
}


ArmConfig vm_config() {
  const char* path = std::getenv("I2A_ARM_CONFIG");
  auto r = read_arm_config(path != nullptr ? path : "");
  EXPECT_TRUE(r.is_ok()) << r.status().message();
  ArmConfig c = r.value();
  c.bus.interface = "vcan0";
  // An emulated CPU shared with other work stalls now and then for a few ms:
  // the deadline is wider than on hardware (figures are printed, not hidden).
  const char* timeout_us = std::getenv("I2A_VM_REPLY_TIMEOUT_US");
  c.bus.reply_timeout_ns = 1000 * static_cast<int64_t>(timeout_us != nullptr ? std::atoi(timeout_us) : 200000);
  return c;
}

#define SKIP_WITHOUT_SIM()                                                                          \
  do {                                                                                              \
    SKIP_WITHOUT_CAN();                                                                             \
    if (std::getenv("I2A_SIM_MOTORS") == nullptr || std::getenv("I2A_ARM_CONFIG") == nullptr)       \
      GTEST_SKIP() << "set I2A_SIM_MOTORS and I2A_ARM_CONFIG (the VM script does)";                 \
  } while (0)

struct Percentiles {
  double median_us, p99_us, max_us;
};
Percentiles percentiles(std::vector<int64_t> v) {
  std::sort(v.begin(), v.end());
  if (v.empty()) return {0, 0, 0};
  auto at = [&](double q) { return static_cast<double>(v[static_cast<size_t>(q * static_cast<double>(v.size() - 1))]) / 1000.0; };
  return {at(0.5), at(0.99), static_cast<double>(v.back()) / 1000.0};
}

CanArmCommand hold_command(const ArmConfig& c, const std::array<double, kMaxCanMotors>& q, double t, double amp) {
  CanArmCommand cmd;
  const double w = 2 * M_PI * 0.5;
  for (size_t i = 0; i < c.joint_count + (c.gripper.present ? 1 : 0); ++i) {
    const MotorConfig& m = i < c.joint_count ? c.joints[i].motor : c.gripper.motor;
    const double a = i < c.joint_count ? amp : 0.0;
    cmd.motors[i] = MitCommand{q[i] + a * std::sin(w * t), a * w * std::cos(w * t), m.kp, m.kd, 0.0};
  }
  return cmd;
}

TEST(CanVcan, ArmAtOneKilohertzAgainstSimulatedMotorProcess) {
  SKIP_WITHOUT_SIM();
  ArmConfig c = vm_config();
  testing::SimMotorsProcess sim("");
  ASSERT_TRUE(sim.ready());
  auto bus = open_bus("vcan0", c.bus.fd, ReceiveFilters::everything());
  ASSERT_TRUE(bus);
  CanArm arm(c, bus.get());
  CanArmState s;
  ASSERT_TRUE(arm.enable(&s).is_ok()) << arm.fault().message.data();
  std::array<double, kMaxCanMotors> centre{};
  for (size_t i = 0; i < arm.motor_count(); ++i) {
    const MotorConfig& m = i < c.joint_count ? c.joints[i].motor : c.gripper.motor;
    centre[i] = std::clamp(s.motors[i].q, m.min_rad + 0.1, m.max_rad - 0.1);
  }
  const char* seconds_env = std::getenv("I2A_VM_SECONDS");
  const int ticks = static_cast<int>(1000 * (seconds_env != nullptr ? std::atof(seconds_env) : 2.0));
  std::vector<int64_t> round_trip, cycle, tick_late;
  round_trip.reserve(static_cast<size_t>(ticks) * arm.motor_count());
  cycle.reserve(static_cast<size_t>(ticks));
  tick_late.reserve(static_cast<size_t>(ticks));
  // Absolute 1 ms deadlines; a tick that ends past the next deadline skips
  // to the following one (counted as missed, as a real-time loop would).
  int64_t next = monotonic_ns();
  int missed = 0, over_1ms = 0;
  for (int t = 0; t < ticks; ++t) {
    next += 1000000;
    const int64_t now = monotonic_ns();
    if (now > next) {
      const int64_t behind = (now - next) / 1000000 + 1;
      missed += static_cast<int>(behind);
      next += behind * 1000000;
    }
    const timespec wake{static_cast<time_t>(next / 1000000000), static_cast<long>(next % 1000000000)};
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &wake, nullptr);
    tick_late.push_back(monotonic_ns() - next);
    // Ramp the motion in over the first 200 ticks (no step at the start).
    const double amp = 0.15 * std::min(1.0, t / 200.0);
    ASSERT_TRUE(arm.cycle(hold_command(c, centre, t * 1e-3, amp), &s)) << "tick " << t << ": " << arm.fault().message.data();
    cycle.push_back(s.cycle_ns);
    if (s.cycle_ns > 1000000) ++over_1ms;
    for (size_t i = 0; i < arm.motor_count(); ++i) {
      round_trip.push_back(s.motors[i].round_trip_ns);
      // Kernel receive times fall inside the exchange (same tick, after the send).
      ASSERT_GE(s.motors[i].round_trip_ns, 0) << "tick " << t << " motor " << i;
      ASSERT_LE(s.motors[i].round_trip_ns, s.cycle_ns + 1000000) << "tick " << t << " motor " << i;
    }
  }
  arm.disable();
  const Percentiles rt = percentiles(round_trip), cy = percentiles(cycle), late = percentiles(tick_late);
  std::printf("I2A-VM-INFO ticks=%d motors=%zu round_trip_us median=%.1f p99=%.1f max=%.1f\n", ticks,
              arm.motor_count(), rt.median_us, rt.p99_us, rt.max_us);
  std::printf("I2A-VM-INFO bus_exchange_per_tick_us median=%.1f p99=%.1f max=%.1f over_1ms=%d\n", cy.median_us,
              cy.p99_us, cy.max_us, over_1ms);
  std::printf("I2A-VM-INFO tick_wakeup_late_us median=%.1f p99=%.1f max=%.1f missed_ticks=%d\n", late.median_us,
              late.p99_us, late.max_us, missed);
  EXPECT_EQ(arm.fault().kind, BusFaultKind::kNone);
}

// The project's loop, unchanged, on the real kernel stack: ControlLoop +
// ChunkPlanner + MonotonicPacer (1 ms deadlines) driving CanRobotTarget on
// vcan0 against the simulated motor process, one keypose and a gripper move.
class KeyposeOnce final : public targets::TickHandler {
 public:
  KeyposeOnce(control::ControlLoop& loop, control::ChunkPlanner& planner, robot::JointVector goal, int64_t ticks)
      : loop_(loop), planner_(planner), goal_(goal), ticks_(ticks) {}
  targets::JointCommand on_tick(const targets::RobotState& state, int elapsed) noexcept override {
    tick_ += elapsed;
    ++calls;
    loop_.heartbeat();
    // Submit once; again if a stall jumped over the chunk's switch tick (the loop drops it as stale).
    const int64_t stale = loop_.counters().chunks_stale.load();
    if (tick_ >= 5 && (!submitted || (stale > stale_seen_ && loop_.counters().chunks_switched.load() == 0))) {
      stale_seen_ = stale;
      control::SubmitResult r;
      submit_status = planner_.submit(std::span<const robot::JointVector>(&goal_, 1), tick_, state.q, &r);
      submitted = true;
      ++submissions;
    }
    last = state;
    targets::JointCommand c = loop_.on_tick(state, elapsed);
    // Finish 300 ticks after the loop commands the goal (the motors settle), or at the cap.
    double off = 0.0;
    for (int j = 0; j < robot::kArmDof; ++j) off = std::max(off, std::fabs(c.q[j] - goal_[j]));
    if (off < 1e-9 && at_goal_tick < 0) at_goal_tick = tick_;
    if (tick_ >= ticks_ || (at_goal_tick >= 0 && tick_ >= at_goal_tick + 300)) c.motion_finished = true;
    return c;
  }
  int64_t at_goal_tick = -1, calls = 0;
  bool submitted = false;
  int submissions = 0;
  Status submit_status;
  targets::RobotState last;

 private:
  control::ControlLoop& loop_;
  control::ChunkPlanner& planner_;
  robot::JointVector goal_;
  int64_t ticks_, tick_ = 0;
  int64_t stale_seen_ = 0;
};

TEST(CanVcan, ControlLoopThroughTheRobotTarget) {
  SKIP_WITHOUT_SIM();
  ArmConfig c = vm_config();
  // The planner checks paths against the Franka's joint ranges; OpenArm's
  // joint 4 ([0, 2.4] rad) is counted the other way round here to fit the
  // Panda's [-3.07, -0.07] (same motor angles; see can_control_loop_test).
  c.joints[3].motor.direction = 1;
  c.joints[3].motor.min_rad = -2.4;
  c.joints[3].motor.max_rad = -0.1;
  testing::SimMotorsProcess sim("");
  ASSERT_TRUE(sim.ready());
  auto bus = open_bus("vcan0", c.bus.fd, ReceiveFilters::everything());
  ASSERT_TRUE(bus);
  // TCG emulation cannot finish an 8-motor exchange within 1 ms (see the
  // figures of the 1 ms-deadline test above) and the loop drops a chunk whose
  // switch tick a late tick jumped over, so by default the loop runs unpaced
  // here: one tick per exchange, as fast as the kernel stack and the motor
  // process answer. I2A_VM_LOOP_PERIOD_US > 0 paces it with MonotonicPacer.
  const char* period_env = std::getenv("I2A_VM_LOOP_PERIOD_US");
  const int64_t period_us = period_env != nullptr ? std::atoll(period_env) : 0;
  control::MonotonicPacer pacer(std::max<int64_t>(period_us, 1) * 1000);
  CanTargetConfig tc;
  tc.arm = c;
  tc.transport = bus.get();
  tc.pacer = period_us > 0 ? &pacer : nullptr;
  tc.max_missed_ticks = 1000000;  // paced: late ticks are counted (and printed), not fatal
  auto target = CanRobotTarget::create(tc);
  ASSERT_TRUE(target.is_ok()) << target.status().message();
  targets::RobotState s;
  ASSERT_EQ(target.value()->read_once(&s), targets::TargetError::kNone);
  robot::JointVector goal = s.q;
  goal[0] += 0.3;
  goal[1] += 0.2;
  goal[3] += 0.25;
  goal[5] += 0.1;
  control::ControlLoop loop(control::LoopConfig{target.value()->model()});
  // A switch tick far enough ahead that an emulator stall cannot make the chunk stale.
  control::PlannerConfig planner_config{target.value()->model()};
  planner_config.lead_ticks = 200;
  control::ChunkPlanner planner(loop, planner_config);
  // The keypose takes about a second of loop time at the Franka's limits.
  const int64_t ticks = 4000;
  KeyposeOnce driver(loop, planner, goal, ticks);
  pacer.start();
  const int64_t start = monotonic_ns();
  ASSERT_EQ(target.value()->run(driver), targets::TargetError::kNone) << target.value()->last_fault().message.data();
  const double wall_s = static_cast<double>(monotonic_ns() - start) * 1e-9;
  ASSERT_TRUE(driver.submit_status.is_ok()) << driver.submit_status.message();
  std::printf("I2A-VM-INFO control_loop period_us=%lld handler_calls=%lld wall=%.2fs periods=%lld missed_ticks=%lld "
              "overruns=%lld wakeup_late_us p50=%.0f p99=%.0f max=%.0f submissions=%d\n",
              static_cast<long long>(period_us), static_cast<long long>(driver.calls), wall_s, static_cast<long long>(pacer.ticks() + pacer.missed_ticks()),
              static_cast<long long>(pacer.missed_ticks()), static_cast<long long>(pacer.overruns()),
              pacer.latency().percentile_us(0.5), pacer.latency().percentile_us(0.99),
              static_cast<double>(pacer.latency().max_ns()) / 1000.0, driver.submissions);
  std::printf("I2A-VM-INFO control_loop limit_interventions=%lld\n",
              static_cast<long long>(loop.counters().limit_interventions.load()));
  EXPECT_EQ(loop.counters().chunks_switched.load(), 1);
  // Late ticks make the loop's rate limiter step in; without them it must not.
  if (period_us == 0) {
    EXPECT_EQ(loop.counters().limit_interventions.load(), 0);
  }
  ASSERT_GE(driver.at_goal_tick, 0) << "the loop never commanded the goal";
  std::printf("I2A-VM-INFO control_loop goal commanded at loop tick %lld\n", static_cast<long long>(driver.at_goal_tick));
  for (int j = 0; j < robot::kArmDof; ++j) EXPECT_NEAR(driver.last.q[j], goal[j], 0.02) << "joint " << j;
  targets::GripperCommand close{targets::GripperCommand::Kind::kMove, 0.03, 0.2};
  EXPECT_EQ(target.value()->gripper(close), targets::TargetError::kNone);
  EXPECT_NEAR(target.value()->gripper_width(), 0.03, 0.003);
  target.value()->shut_down();
}

struct VmFault {
  const char* sim;
  BusFaultKind expected;
};

class CanVcanFault : public ::testing::TestWithParam<VmFault> {};

TEST_P(CanVcanFault, EndsInSafeStopSeenOnTheBus) {
  SKIP_WITHOUT_SIM();
  const VmFault vf = GetParam();
  ArmConfig c = vm_config();
  testing::SimMotorsProcess sim(std::string(vf.sim) + ":3:30");
  ASSERT_TRUE(sim.ready());
  auto bus = open_bus("vcan0", c.bus.fd, ReceiveFilters::everything());
  // The monitor hears the arm's frames (vcan loopback to other sockets).
  auto monitor = open_bus("vcan0", c.bus.fd, ReceiveFilters::accept_all());
  ASSERT_TRUE(bus && monitor);
  CanArm arm(c, bus.get());
  CanArmState s;
  ASSERT_TRUE(arm.enable(&s).is_ok()) << arm.fault().message.data();
  std::array<double, kMaxCanMotors> q{};
  for (size_t i = 0; i < arm.motor_count(); ++i) {
    const MotorConfig& m = i < c.joint_count ? c.joints[i].motor : c.gripper.motor;
    q[i] = std::clamp(s.motors[i].q, m.min_rad, m.max_rad);
  }
  // The last two frames to every motor, as the monitor hears them (drained
  // every tick: a socket's receive queue holds only a few hundred frames).
  std::array<std::array<BusFrame, 2>, kMaxCanMotors> last{};
  auto drain_monitor = [&](int64_t deadline) {
    BusFrame f;
    while (monitor->receive(&f, deadline) == RxOutcome::kFrame) {
      for (size_t i = 0; i < arm.motor_count(); ++i) {
        const MotorConfig& m = i < c.joint_count ? c.joints[i].motor : c.gripper.motor;
        if (f.frame.can_id == m.send_id) {
          last[i][1] = last[i][0];
          last[i][0] = f;
        }
      }
    }
  };
  int ok = 0;
  while (ok < 500 && arm.cycle(hold_command(c, q, 0.0, 0.0), &s)) {
    ++ok;
    drain_monitor(monotonic_ns());
  }
  EXPECT_EQ(ok, 30);
  EXPECT_EQ(arm.fault().kind, vf.expected) << arm.fault().message.data();
  std::printf("fault seen: %s\n", arm.fault().message.data());
  drain_monitor(monotonic_ns() + 50000000);
  for (size_t i = 0; i < arm.motor_count(); ++i) {
    const MotorConfig& m = i < c.joint_count ? c.joints[i].motor : c.gripper.motor;
    SpecialCommand special;
    EXPECT_TRUE(is_special_command(last[i][0].frame.data, last[i][0].frame.len, &special) &&
                special == SpecialCommand::kDisable)
        << "motor " << i;
    ASSERT_FALSE(is_special_command(last[i][1].frame.data, last[i][1].frame.len, &special)) << "motor " << i;
    const MitCommand stop = decode_mit_command(*m.model, last[i][1].frame.data);
    EXPECT_EQ(stop.kp, 0.0) << "motor " << i;
    EXPECT_LE(std::fabs(stop.dq), 2 * m.model->v_max / 4095.0) << "motor " << i;
  }
}

INSTANTIATE_TEST_SUITE_P(BadBus, CanVcanFault,
                         ::testing::Values(VmFault{"silent", BusFaultKind::kMotorTimeout},
                                           VmFault{"error_state", BusFaultKind::kMotorError},
                                           VmFault{"wrong_dlc", BusFaultKind::kWrongDlc},
                                           VmFault{"wrong_id_byte", BusFaultKind::kMalformedFrame},
                                           VmFault{"jump", BusFaultKind::kFeedbackJump},
                                           VmFault{"out_of_range", BusFaultKind::kFeedbackOutOfRange},
                                           VmFault{"error_frame", BusFaultKind::kErrorFrame},
                                           VmFault{"bus_off", BusFaultKind::kBusOff},
                                           VmFault{"unknown_frame", BusFaultKind::kUnknownFrame}));

}  // namespace
}  // namespace i2a::can
