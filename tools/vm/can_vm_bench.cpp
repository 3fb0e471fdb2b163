// can_vm_bench: timing of the CAN arm on a real kernel CAN stack, run in the
// test VM after can_vcan_test (tools/vm/vm-init.sh). The arm (8 motors of
// the arm config) exchanges with the simulated motor process on vcan0 on
// 1 ms absolute deadlines; the baseline, in the same run, is the same
// exchange over the socketpair bus with the motors on a thread. Prints
// median / p99 / max of each motor's round trip (kernel receive time of its
// feedback minus the batch send), of the exchange per tick, of the wake-up
// lateness, and the vcan / socketpair ratio of the exchange medians.
//
//   can_vm_bench [--ticks N]      (I2A_SIM_MOTORS, I2A_ARM_CONFIG as for the test)
#include <sched.h>
#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "targets/can/can_arm.h"
#include "targets/can/simulated_motors.h"
#include "targets/can/socketcan_transport.h"
#include "targets/can/socketpair_transport.h"
#include "tests/targets/can/sim_motors_process.h"

namespace {

using namespace i2a::can;

struct Stats {
  double median_us, p99_us, max_us;
};
Stats stats(std::vector<int64_t> v) {
  if (v.empty()) return {0, 0, 0};
  std::sort(v.begin(), v.end());
  auto at = [&](double q) { return static_cast<double>(v[static_cast<size_t>(q * static_cast<double>(v.size() - 1))]) / 1e3; };
  return {at(0.5), at(0.99), static_cast<double>(v.back()) / 1e3};
}

CanArmCommand hold(const ArmConfig& c, const CanArmState& s) {
  CanArmCommand cmd;
  for (size_t i = 0; i < s.motor_count; ++i) {
    const MotorConfig& m = i < c.joint_count ? c.joints[i].motor : c.gripper.motor;
    cmd.motors[i] = MitCommand{std::clamp(s.motors[i].q, m.min_rad, m.max_rad), 0.0, m.kp, m.kd, 0.0};
  }
  return cmd;
}

// I2A_LOOP_CPU / I2A_SIM_CPU (set by the VM script with 2 vCPUs): the
// exchanging thread and the motors on different vCPUs, as in can_vcan_test.
void pin_to_env_cpu(const char* var) {
  const char* cpu = std::getenv(var);
  if (cpu == nullptr) return;
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(std::atoi(cpu), &set);
  if (sched_setaffinity(0, sizeof(set), &set) != 0) std::fprintf(stderr, "can_vm_bench: cannot pin to %s=%s\n", var, cpu);
}

int fail(const char* what, const char* detail) {
  std::fprintf(stderr, "can_vm_bench: %s: %s\n", what, detail);
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  int ticks = 3000;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (std::strcmp(argv[i], "--ticks") == 0) ticks = std::atoi(argv[i + 1]);
  }
  const char* config_path = std::getenv("I2A_ARM_CONFIG");
  auto config = read_arm_config(config_path != nullptr ? config_path : "");
  if (!config.is_ok()) return fail("config", config.status().message().c_str());
  ArmConfig c = config.value();
  c.bus.interface = "vcan0";
  c.bus.reply_timeout_ns = 500000000;  // an emulated CPU on a loaded host stalls; the figures show by how much
  pin_to_env_cpu("I2A_LOOP_CPU");

  // vcan0 against the motor process, 1 ms absolute deadlines (a late tick skips to the next deadline).
  std::vector<std::vector<int64_t>> round_trip(kMaxCanMotors);
  std::vector<int64_t> exchange, late;
  int missed = 0;
  size_t motors = 0;
  {
    i2a::can::testing::SimMotorsProcess sim("");
    if (!sim.ready()) return fail("i2a-can-sim-motors", "did not start");
    SocketCanOptions o;
    o.interface = "vcan0";
    o.fd = c.bus.fd;
    o.filters = ReceiveFilters::everything();
    auto bus = SocketCanTransport::open(o);
    if (!bus.is_ok()) return fail("vcan0", bus.status().message().c_str());
    CanArm arm(c, bus.value().get());
    CanArmState s;
    if (!arm.enable(&s).is_ok()) return fail("enable", arm.fault().message.data());
    motors = arm.motor_count();
    exchange.reserve(static_cast<size_t>(ticks));
    late.reserve(static_cast<size_t>(ticks));
    int64_t next = monotonic_ns();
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
      late.push_back(monotonic_ns() - next);
      if (!arm.cycle(hold(c, s), &s)) return fail("vcan0 cycle", arm.fault().message.data());
      exchange.push_back(s.cycle_ns);
      for (size_t i = 0; i < motors; ++i) round_trip[i].push_back(s.motors[i].round_trip_ns);
    }
    arm.disable();
  }
  // Baseline: the socketpair bus, motors on a thread, same VM, unpaced.
  std::vector<int64_t> base;
  {
    auto pair = SocketpairTransport::create(c.bus.fd, ReceiveFilters::everything());
    if (!pair.is_ok()) return fail("socketpair", pair.status().message().c_str());
    SimulatedMotors sim(c, pair.value().motors.get());
    std::thread serving([&] {
      pin_to_env_cpu("I2A_SIM_CPU");
      while (sim.serve_until(monotonic_ns() + 5000000)) {
      }
    });
    CanArm arm(c, pair.value().host.get());
    CanArmState s;
    bool ok = arm.enable(&s).is_ok();
    for (int t = 0; ok && t < ticks; ++t) {
      ok = arm.cycle(hold(c, s), &s);
      base.push_back(s.cycle_ns);
    }
    arm.disable();
    pair.value().host->shut_down();
    serving.join();
    if (!ok) return fail("socketpair cycle", arm.fault().message.data());
  }
  std::printf("I2A-VM-BENCH %d ticks, %zu motors (CAN %s), 1 ms deadlines on vcan0; microseconds median / p99 / max\n", ticks,
              motors, c.bus.fd ? "FD" : "classic");
  for (size_t i = 0; i < motors; ++i) {
    const Stats r = stats(round_trip[i]);
    const MotorConfig& m = i < c.joint_count ? c.joints[i].motor : c.gripper.motor;
    std::printf("I2A-VM-BENCH round trip motor %zu (%s, id 0x%03X): %.0f / %.0f / %.0f\n", i, m.model->name, m.send_id,
                r.median_us, r.p99_us, r.max_us);
  }
  const Stats e = stats(exchange), b = stats(base), l = stats(late);
  int over = 0;
  for (int64_t x : exchange) over += x > 1000000 ? 1 : 0;
  std::printf("I2A-VM-BENCH exchange per tick, vcan0: %.0f / %.0f / %.0f (%d of %zu over 1 ms)\n", e.median_us, e.p99_us,
              e.max_us, over, exchange.size());
  std::printf("I2A-VM-BENCH exchange per tick, socketpair baseline: %.0f / %.0f / %.0f\n", b.median_us, b.p99_us, b.max_us);
  std::printf("I2A-VM-BENCH ratio vcan0 / socketpair (medians): %.2f\n", e.median_us / b.median_us);
  std::printf("I2A-VM-BENCH wake-up lateness: %.0f / %.0f / %.0f; missed periods %d\n", l.median_us, l.p99_us, l.max_us,
              missed);
  return 0;
}
