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
// 3. The timing test: ControlLoop + ChunkPlanner through CanRobotTarget,
//    paced at 1 ms, for I2A_VM_SECONDS; where each tick goes is printed as
//    I2A-VM-BENCH lines (docs/can.md, "Tests and the VM").
#include <gtest/gtest.h>

#include <fcntl.h>
#include <linux/can/error.h>
#include <signal.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <sched.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <thread>

#include "control/chunk_planner.h"
#include "control/control_loop.h"
#include "control/joint_move.h"
#include "control/monotonic_pacer.h"
#include "targets/can/arm_bus.h"
#include "targets/can/can_arm.h"
#include "targets/can/can_bus_target.h"
#include "targets/can/can_robot_target.h"
#include "targets/can/socketpair_transport.h"
#include "tests/targets/can/keypose_driver.h"
#include "tests/targets/can/sim_motors_process.h"
#include "tests/targets/can/vm_tick_timing.h"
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
  // An emulated CPU shared with other work stalls now and then, on a loaded
  // host for a few hundred ms: the deadline is far wider than on hardware
  // (the figures are printed, not hidden).
  const char* timeout_us = std::getenv("I2A_VM_REPLY_TIMEOUT_US");
  c.bus.reply_timeout_ns = 1000 * static_cast<int64_t>(timeout_us != nullptr ? std::atoi(timeout_us) : 1000000);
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
      // Skipped periods count: the run lasts `ticks` periods whatever the host's speed.
      t += static_cast<int>(behind);
      if (t >= ticks) break;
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
  std::printf("I2A-VM-INFO periods=%d exchanges=%zu motors=%zu round_trip_us median=%.1f p99=%.1f max=%.1f\n", ticks,
              cycle.size(), arm.motor_count(), rt.median_us, rt.p99_us, rt.max_us);
  std::printf("I2A-VM-INFO bus_exchange_per_tick_us median=%.1f p99=%.1f max=%.1f over_1ms=%d\n", cy.median_us,
              cy.p99_us, cy.max_us, over_1ms);
  std::printf("I2A-VM-INFO tick_wakeup_late_us median=%.1f p99=%.1f max=%.1f missed_ticks=%d\n", late.median_us,
              late.p99_us, late.max_us, missed);
  EXPECT_EQ(arm.fault().kind, BusFaultKind::kNone);
}

// The project's loop, unchanged, on the real kernel stack: ControlLoop +
// ChunkPlanner + MonotonicPacer (1 ms absolute deadlines) driving
// CanRobotTarget on vcan0 against the simulated motor process. The driver
// sends the arm to a keypose and back, again and again, for I2A_VM_SECONDS
// of loop time, and checks every command against the arm's limits.
class KeyposeCycle final : public targets::TickHandler {
 public:
  KeyposeCycle(control::ControlLoop& loop, control::ChunkPlanner& planner, const ArmConfig& arm,
               std::array<robot::JointVector, 2> goals, int64_t ticks, testing::TimedPacer* pacer,
               testing::TimedTransport* bus, size_t samples)
      : tick_period(samples), tick_pacer(samples), tick_bus(samples), tick_loop(samples), tick_rest(samples),
        loop_(loop), planner_(planner), arm_(arm), goals_(goals), ticks_(ticks), pacer_(pacer), bus_(bus) {}

  targets::JointCommand on_tick(const targets::RobotState& state, int elapsed) noexcept override {
    const int64_t entry = monotonic_ns();
    if (calls > 0) {
      // The previous tick, split: waiting for the deadline, the bus
      // exchange, the loop's on_tick, and the rest of the target's tick
      // (state, O_T_EE kinematics, command checks).
      const int64_t period = entry - last_entry_;
      const int64_t waited = pacer_ != nullptr ? pacer_->waiting_ns() - last_wait_ : 0;
      const int64_t bus = bus_->busy_ns() - last_bus_;
      tick_period.add(period);
      tick_pacer.add(waited);
      tick_bus.add(bus);
      tick_loop.add(last_loop_ns_);
      tick_rest.add(period - waited - bus - last_loop_ns_);
    }
    last_entry_ = entry;
    last_wait_ = pacer_ != nullptr ? pacer_->waiting_ns() : 0;
    last_bus_ = bus_->busy_ns();
    tick_ += elapsed;
    ++calls;
    loop_.heartbeat();
    const robot::JointVector& goal = goals_[static_cast<size_t>(goal_index_)];
    // Submit a keypose; again if a late tick jumped over the chunk's switch
    // tick (the loop drops it as stale, docs/can.md).
    const int64_t stale = loop_.counters().chunks_stale.load();
    const int64_t switched = loop_.counters().chunks_switched.load();
    if (tick_ >= next_submit_tick_ && (!submitted_ || (stale > stale_seen_ && switched == switched_seen_))) {
      if (submitted_) ++resubmissions;
      stale_seen_ = stale;
      switched_seen_ = switched;
      control::SubmitResult r;
      const Status st = planner_.submit(std::span<const robot::JointVector>(&goal, 1), tick_, state.q, &r);
      if (!st.is_ok() && submit_status.is_ok()) submit_status = st;
      submitted_ = true;
    }
    const int64_t loop_start = monotonic_ns();
    targets::JointCommand c = loop_.on_tick(state, elapsed);
    last_loop_ns_ = monotonic_ns() - loop_start;
    // Inside the arm's own limits: position, and the velocity the target
    // will send (backward difference over the periods that passed).
    for (int j = 0; j < robot::kArmDof; ++j) {
      const MotorConfig& m = arm_.joints[static_cast<size_t>(j)].motor;
      if (!(c.q[j] >= m.min_rad && c.q[j] <= m.max_rad)) ++limit_violations;
      if (calls > 1 && std::fabs(c.q[j] - last_command_[j]) / (1e-3 * std::max(elapsed, 1)) > m.max_velocity) {
        ++limit_violations;
      }
    }
    last_command_ = c.q;
    double off = 0.0, err = 0.0;
    for (int j = 0; j < robot::kArmDof; ++j) {
      off = std::max(off, std::fabs(c.q[j] - goal[j]));
      err = std::max(err, std::fabs(state.q[j] - goal[j]));
    }
    // The command ends exactly on the keypose; 1 mrad only marks the approach.
    if (submitted_) closest_command = std::min(closest_command, off);
    if (submitted_ && off < 1e-3 && at_goal_tick_ < 0) at_goal_tick_ = tick_;
    // 200 ticks after the goal is commanded the motors have settled: the goal is reached; next keypose.
    if (at_goal_tick_ >= 0 && tick_ >= at_goal_tick_ + 200) {
      ++goals_reached;
      worst_goal_error = std::max(worst_goal_error, err);
      at_goal_tick_ = -1;
      submitted_ = false;
      goal_index_ ^= 1;
      next_submit_tick_ = tick_ + 1;
      if (tick_ >= ticks_) finished_at_goal = true;
    }
    // After the run's time, the keypose being followed is finished (however
    // few periods a slow host meets: the motors hold over a missed period
    // and the loop's clock waits with them), up to a cap.
    if (finished_at_goal || tick_ >= ticks_ + kMaxExtraPeriods) c.motion_finished = true;
    return c;
  }

  static constexpr int64_t kMaxExtraPeriods = 30000;  // 30 s past the run's time
  int64_t calls = 0, resubmissions = 0, limit_violations = 0;
  int goals_reached = 0;
  bool finished_at_goal = false;
  double worst_goal_error = 0.0;
  double closest_command = 1e9;  // rad, the command's closest approach to the keypose being followed
  Status submit_status;
  testing::Samples tick_period, tick_pacer, tick_bus, tick_loop, tick_rest;

 private:
  control::ControlLoop& loop_;
  control::ChunkPlanner& planner_;
  const ArmConfig& arm_;
  std::array<robot::JointVector, 2> goals_;
  int64_t ticks_, tick_ = 0, next_submit_tick_ = 5, at_goal_tick_ = -1;
  int goal_index_ = 0;
  bool submitted_ = false;
  int64_t stale_seen_ = 0, switched_seen_ = 0;
  testing::TimedPacer* pacer_;
  testing::TimedTransport* bus_;
  int64_t last_entry_ = 0, last_wait_ = 0, last_bus_ = 0, last_loop_ns_ = 0;
  robot::JointVector last_command_{};
};

// The arm's own description (joint ranges and limits from the config) is
// what the loop and the planner take (RobotTarget::model()).
ArmConfig loop_config() { return vm_config(); }

// With 2 vCPUs the VM script sets I2A_LOOP_CPU (and I2A_SIM_CPU for the
// motor process): the loop then owns one vCPU, as on the real PC.
void pin_to_env_cpu(const char* var) {
  const char* cpu = std::getenv(var);
  if (cpu == nullptr) return;
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(std::atoi(cpu), &set);
  EXPECT_EQ(sched_setaffinity(0, sizeof(set), &set), 0) << var << "=" << cpu;
}

int64_t env_int(const char* var, int64_t fallback) {
  const char* v = std::getenv(var);
  return v != nullptr ? std::atoll(v) : fallback;
}

void print_bench(const char* what, const testing::Percentiles& p, const char* extra = "") {
  std::printf("I2A-VM-BENCH %-34s p50=%8.1f p99=%8.1f max=%8.1f us%s\n", what, p.p50_us, p.p99_us, p.max_us, extra);
}

// The timing test: the paced loop for I2A_VM_SECONDS (default 3) at 1 kHz.
// Asserted whatever the host's speed: every command inside the arm's
// limits, every keypose reached, no lost frame (every command answered),
// no bus fault. Printed (they depend on the host): per-motor round trips,
// where a tick goes, wake-up lateness, overruns, missed periods, stale chunks.
TEST(CanVcan, PacedControlLoopTiming) {
  SKIP_WITHOUT_SIM();
  const ArmConfig c = loop_config();
  pin_to_env_cpu("I2A_LOOP_CPU");
  setenv("I2A_SIM_REPORT", "1", 1);  // the motor process prints its reply time when it ends
  testing::SimMotorsProcess sim("");
  unsetenv("I2A_SIM_REPORT");
  ASSERT_TRUE(sim.ready());
  auto socket = open_bus("vcan0", c.bus.fd, ReceiveFilters::everything());
  ASSERT_TRUE(socket);
  const int64_t seconds = std::max<int64_t>(1, env_int("I2A_VM_SECONDS", 3));
  const int64_t period_us = env_int("I2A_VM_LOOP_PERIOD_US", 1000);
  const size_t samples = static_cast<size_t>(seconds) * 1000 + 6000;
  testing::TimedTransport bus(c, socket.get(), samples);
  control::MonotonicPacer pacer(std::max<int64_t>(period_us, 1) * 1000);
  testing::TimedPacer timed_pacer(pacer);
  CanTargetConfig tc;
  tc.arm = c;
  tc.transport = &bus;
  tc.pacer = period_us > 0 ? &timed_pacer : nullptr;
  tc.max_missed_ticks = 1000000;  // late ticks are counted and printed, not fatal
  auto target = CanRobotTarget::create(tc);
  ASSERT_TRUE(target.is_ok()) << target.status().message();
  targets::RobotState s;
  ASSERT_EQ(target.value()->read_once(&s), targets::TargetError::kNone);
  const robot::JointVector goal = testing::keypose_goal_from(s.q);
  control::ControlLoop loop(control::loop_config_for(*target.value()));
  control::PlannerConfig planner_config{target.value()->model()};
  // A switch tick far enough ahead that an emulator stall rarely makes the chunk stale.
  planner_config.lead_ticks = 200;
  control::ChunkPlanner planner(loop, planner_config);
  KeyposeCycle driver(loop, planner, c, {goal, s.q}, seconds * 1000, period_us > 0 ? &timed_pacer : nullptr, &bus,
                      samples);
  bus.reset_counts();
  pacer.start();
  const int64_t start = monotonic_ns();
  const targets::TargetError result = target.value()->run(driver);
  const double wall_s = static_cast<double>(monotonic_ns() - start) * 1e-9;

  std::printf("I2A-VM-BENCH paced loop: period_us=%lld seconds=%lld wall=%.2fs ticks=%lld missed_periods=%lld "
              "overruns=%lld goals_reached=%d chunks_stale=%lld resubmissions=%lld limit_interventions=%lld\n",
              static_cast<long long>(period_us), static_cast<long long>(seconds), wall_s,
              static_cast<long long>(driver.calls), static_cast<long long>(pacer.missed_ticks()),
              static_cast<long long>(pacer.overruns()), driver.goals_reached,
              static_cast<long long>(loop.counters().chunks_stale.load()),
              static_cast<long long>(driver.resubmissions),
              static_cast<long long>(loop.counters().limit_interventions.load()));
  std::printf("I2A-VM-BENCH paced loop: chunks_switched=%lld mismatched=%lld brakes=%lld rejoins=%lld "
              "closest_command_to_goal=%.4f rad\n",
              static_cast<long long>(loop.counters().chunks_switched.load()),
              static_cast<long long>(loop.counters().chunks_mismatched.load()),
              static_cast<long long>(loop.counters().brakes.load()), static_cast<long long>(loop.counters().rejoins.load()),
              driver.closest_command);
  const int64_t periods = pacer.ticks() + pacer.missed_ticks();
  const int64_t met = pacer.ticks() - pacer.overruns();
  std::printf("I2A-VM-BENCH paced loop: periods met %lld of %lld (%.1f %%)\n", static_cast<long long>(met),
              static_cast<long long>(periods), periods > 0 ? 100.0 * static_cast<double>(met) / static_cast<double>(periods) : 0.0);
  print_bench("tick wake-up lateness",
              testing::Percentiles{pacer.latency().percentile_us(0.5), pacer.latency().percentile_us(0.99),
                                   static_cast<double>(pacer.latency().max_ns()) / 1e3});
  print_bench("tick period (handler to handler)", driver.tick_period.percentiles());
  print_bench("  waiting for the deadline", driver.tick_pacer.percentiles());
  print_bench("  bus exchange (send + receive)", driver.tick_bus.percentiles());
  print_bench("  ControlLoop::on_tick", driver.tick_loop.percentiles());
  print_bench("  rest of the target's tick", driver.tick_rest.percentiles());
  char extra[64];
  for (size_t m = 0; m < bus.motor_count(); ++m) {
    char what[48];
    std::snprintf(what, sizeof(what), "round trip motor %zu%s", m, m + 1 == bus.motor_count() ? " (gripper)" : "");
    std::snprintf(extra, sizeof(extra), " (%zu samples)", bus.round_trip(m).size());
    print_bench(what, bus.round_trip(m).percentiles(), extra);
  }

  ASSERT_EQ(result, targets::TargetError::kNone) << target.value()->last_fault().message.data();
  ASSERT_TRUE(driver.submit_status.is_ok()) << driver.submit_status.message();
  EXPECT_EQ(driver.limit_violations, 0) << "commands outside the arm's limits";
  // Every keypose reached, however many periods the host missed (under TCG
  // most of them): the motors hold over a gap and the loop's clock pauses
  // with them (LoopConfig::gaps), so the motion resumes where it stopped;
  // no rejoin is needed, and no limit is touched.
  EXPECT_TRUE(driver.finished_at_goal) << "the loop did not reach its keypose within 30 s after the run";
  EXPECT_GE(driver.goals_reached, 1);
  EXPECT_EQ(loop.counters().rejoins.load(), 0);
  EXPECT_EQ(loop.counters().limit_interventions.load(), 0);
  EXPECT_LT(driver.worst_goal_error, 0.02) << "measured joint off its keypose 200 ticks after the goal was commanded";
  for (size_t m = 0; m < bus.motor_count(); ++m) {
    EXPECT_GT(bus.sent(m), 0) << "motor " << m;
    EXPECT_EQ(bus.received(m), bus.sent(m)) << "motor " << m << ": feedback frames lost";
  }
  EXPECT_EQ(target.value()->last_fault().kind, BusFaultKind::kNone);
  targets::GripperCommand close{targets::GripperCommand::Kind::kMove, 0.03, 0.2};
  EXPECT_EQ(target.value()->gripper(close), targets::TargetError::kNone);
  EXPECT_NEAR(target.value()->gripper_width(), 0.03, 0.003);
  target.value()->shut_down();
}

// The same paced loop with a motor that falls silent after 60 commands: run()
// ends with the communication error, and a monitor socket (drained on the
// motors' vCPU) hears the zero-velocity command and then the disable frame
// as the last two frames to every motor.
// What `i2a move --target can` runs: the config's bus opened and checked
// (CanBusTarget: libsocketcan state, the raw socket, the motors enabled),
// then one joint motion through control::run_joint_move (ChunkPlanner +
// ControlLoop on the real-time thread, paced at 1 kHz) to a goal.
TEST(CanVcan, JointMoveOnTheOpenedBusTarget) {
  SKIP_WITHOUT_SIM();
  const ArmConfig c = vm_config();
  testing::SimMotorsProcess sim("");
  ASSERT_TRUE(sim.ready());
  control::MonotonicPacer pacer;
  CanBusTargetOptions open_options;
  open_options.pacer = &pacer;
  open_options.max_missed_ticks = 1000000;  // under TCG most periods are missed (counted, printed)
  auto opened = CanBusTarget::open(c, open_options);
  ASSERT_TRUE(opened.is_ok()) << opened.status().message();
  CanRobotTarget& target = opened.value()->target();
  targets::RobotState s;
  ASSERT_EQ(target.read_once(&s), targets::TargetError::kNone);
  control::JointMoveOptions options;
  options.goal = s.q;
  options.goal[0] += 0.25;
  options.goal[3] += 0.2;
  options.rt = control::RtMode::kOff;
  options.pacer = &pacer;
  options.timeout_s = 60.0;  // a starved emulator meets few periods; the clock waits with the motors
  const control::JointMoveReport r = control::run_joint_move(target, options);
  double off = 0.0;
  for (int j = 0; j < robot::kArmDof; ++j) off = std::max(off, std::fabs(r.final_q[j] - options.goal[j]));
  std::printf("I2A-VM-BENCH joint move on the opened bus target: %lld ticks, %lld missed, %lld rate-limited, "
              "measured %.4f rad off the goal at the end\n",
              static_cast<long long>(r.ticks), static_cast<long long>(r.missed_ticks),
              static_cast<long long>(r.limit_interventions), off);
  ASSERT_TRUE(r.status.is_ok()) << r.status.message() << " (" << target.last_fault().message.data() << ")";
  EXPECT_EQ(r.error, targets::TargetError::kNone);
  EXPECT_EQ(r.limit_interventions, 0);
  EXPECT_EQ(r.brakes, 0);
  EXPECT_LT(off, 0.05) << "the motors settle on their PD gains";
  EXPECT_EQ(target.last_fault().kind, BusFaultKind::kNone);
  target.shut_down();
}

TEST(CanVcan, PacedControlLoopFaultEndsInSafeStop) {
  SKIP_WITHOUT_SIM();
  const ArmConfig c = loop_config();
  pin_to_env_cpu("I2A_LOOP_CPU");
  testing::SimMotorsProcess sim("silent:3:60");
  ASSERT_TRUE(sim.ready());
  auto socket = open_bus("vcan0", c.bus.fd, ReceiveFilters::everything());
  auto monitor = open_bus("vcan0", c.bus.fd, ReceiveFilters::accept_all());
  ASSERT_TRUE(socket && monitor);
  const size_t motors = c.joint_count + (c.gripper.present ? 1 : 0);
  std::array<std::array<BusFrame, 2>, kMaxCanMotors> last{};
  std::atomic<bool> stop_monitor{false};
  std::thread drain([&] {
    pin_to_env_cpu("I2A_SIM_CPU");
    BusFrame f;
    while (!stop_monitor.load()) {
      while (monitor->receive(&f, monotonic_ns() + 20000000) == RxOutcome::kFrame) {
        for (size_t i = 0; i < motors; ++i) {
          const MotorConfig& m = i < c.joint_count ? c.joints[i].motor : c.gripper.motor;
          if (f.frame.can_id == m.send_id) {
            last[i][1] = last[i][0];
            last[i][0] = f;
          }
        }
      }
    }
  });
  testing::TimedTransport bus(c, socket.get(), 0);
  control::MonotonicPacer pacer(1000000);
  CanTargetConfig tc;
  tc.arm = c;
  tc.transport = &bus;
  tc.pacer = &pacer;
  tc.max_missed_ticks = 1000000;
  auto target = CanRobotTarget::create(tc);
  ASSERT_TRUE(target.is_ok()) << target.status().message();
  targets::RobotState s;
  ASSERT_EQ(target.value()->read_once(&s), targets::TargetError::kNone);
  robot::JointVector goal = s.q;
  goal[0] += 0.3;
  goal[3] += 0.25;
  control::ControlLoop loop(control::loop_config_for(*target.value()));
  control::PlannerConfig planner_config{target.value()->model()};
  planner_config.lead_ticks = 200;
  control::ChunkPlanner planner(loop, planner_config);
  // Keyposes until the fault ends the run (however few ticks a slow host makes).
  KeyposeCycle driver(loop, planner, c, {goal, s.q}, 1000000000, nullptr, &bus, 0);
  pacer.start();
  const targets::TargetError e = target.value()->run(driver);
  EXPECT_EQ(e, targets::TargetError::kCommunicationConstraintsViolation);
  EXPECT_EQ(target.value()->last_fault().kind, BusFaultKind::kMotorTimeout) << target.value()->last_fault().message.data();
  EXPECT_EQ(target.value()->last_fault().motor, 3);
  EXPECT_EQ(driver.limit_violations, 0);
  std::printf("fault seen after %lld loop ticks: %s\n", static_cast<long long>(driver.calls),
              target.value()->last_fault().message.data());
  // Let the monitor hear the stop frames, then stop it.
  const int64_t settle = monotonic_ns() + 100000000;
  while (monotonic_ns() < settle) usleep(10000);
  stop_monitor.store(true);
  drain.join();
  for (size_t i = 0; i < motors; ++i) {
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
