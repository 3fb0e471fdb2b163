// i2a-can-sim-motors: simulated MIT motors of an arm config on a CAN
// interface, until SIGTERM/SIGINT or --seconds.
//
//   i2a-can-sim-motors --config ARM.conf [--interface vcan0]
//                      [--fault KIND:MOTOR:AFTER] [--seconds S]
//
// KIND is one of the SimFaultKind names (silent, error_state, wrong_dlc, ...).
// The motors' socket has kernel filters for the configured send ids, so it
// sees only its own commands. Prints one line when ready ("sim-motors: ready")
// and a summary at the end.
// Environment: I2A_SIM_CPU=N pins the process to CPU N (the test VM puts the
// motors and the control loop on different vCPUs); I2A_SIM_REPORT=1 prints
// the motors' own reply time per wake-up (I2A-VM-BENCH line, stderr) at the end;
// I2A_SIM_REPLY_EACH=1 sends every reply on its own instead of one batch per
// wake-up (to measure what the batch buys).
#include <sched.h>

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "targets/can/simulated_motors.h"
#include "targets/can/socketcan_transport.h"

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

int usage() {
  std::fprintf(stderr, "usage: i2a-can-sim-motors --config ARM.conf [--interface IF] [--fault KIND:MOTOR:AFTER] [--seconds S]\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::string config_path, interface, fault_text;
  double seconds = 0.0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (i + 1 >= argc) return usage();
    if (a == "--config") config_path = argv[++i];
    else if (a == "--interface") interface = argv[++i];
    else if (a == "--fault") fault_text = argv[++i];
    else if (a == "--seconds") seconds = std::atof(argv[++i]);
    else return usage();
  }
  if (config_path.empty()) return usage();
  auto config = i2a::can::read_arm_config(config_path);
  if (!config.is_ok()) {
    std::fprintf(stderr, "i2a-can-sim-motors: %s\n", config.status().message().c_str());
    return 1;
  }
  i2a::can::SimFault fault;
  if (!fault_text.empty()) {
    const size_t c1 = fault_text.find(':');
    const size_t c2 = c1 == std::string::npos ? c1 : fault_text.find(':', c1 + 1);
    if (c2 == std::string::npos || !i2a::can::parse_sim_fault_kind(fault_text.substr(0, c1), &fault.kind)) {
      std::fprintf(stderr, "i2a-can-sim-motors: --fault '%s': expected KIND:MOTOR:AFTER with a known KIND\n",
                   fault_text.c_str());
      return 2;
    }
    fault.motor = std::strtoul(fault_text.c_str() + c1 + 1, nullptr, 10);
    fault.after_commands = static_cast<uint32_t>(std::strtoul(fault_text.c_str() + c2 + 1, nullptr, 10));
  }
  i2a::can::SocketCanOptions options;
  options.interface = interface.empty() ? config->bus.interface : interface;
  options.fd = config->bus.fd;
  options.filters = i2a::can::ReceiveFilters();
  const size_t motors = config->joint_count + (config->gripper.present ? 1 : 0);
  for (size_t i = 0; i < motors; ++i) {
    const auto& m = i < config->joint_count ? config->joints[i].motor : config->gripper.motor;
    options.filters.add_exact_standard_id(m.send_id);
  }
  auto transport = i2a::can::SocketCanTransport::open(options);
  if (!transport.is_ok()) {
    std::fprintf(stderr, "i2a-can-sim-motors: %s\n", transport.status().message().c_str());
    return 1;
  }
  if (const char* cpu = std::getenv("I2A_SIM_CPU")) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(std::atoi(cpu), &set);
    if (sched_setaffinity(0, sizeof(set), &set) != 0) {
      std::fprintf(stderr, "i2a-can-sim-motors: I2A_SIM_CPU=%s: cannot pin to that CPU\n", cpu);
      return 1;
    }
  }
  i2a::can::SimulatedMotors sim(config.value(), transport.value().get());
  sim.set_fault(fault);
  sim.set_real_time(true);  // a process on a bus: the motors move in real time between frames
  const char* reply_each = std::getenv("I2A_SIM_REPLY_EACH");
  sim.set_batch_replies(reply_each == nullptr || std::strcmp(reply_each, "1") != 0);
  std::signal(SIGTERM, on_signal);
  std::signal(SIGINT, on_signal);
  std::printf("sim-motors: ready, %zu motors on %s, fault %s\n", motors, options.interface.c_str(),
              i2a::can::sim_fault_kind_name(fault.kind));
  std::fflush(stdout);
  const int64_t end = seconds > 0.0 ? i2a::can::monotonic_ns() + static_cast<int64_t>(seconds * 1e9) : 0;
  while (g_stop == 0 && (end == 0 || i2a::can::monotonic_ns() < end)) {
    if (!sim.serve_until(i2a::can::monotonic_ns() + 20000000)) {
      std::fprintf(stderr, "i2a-can-sim-motors: %s\n", transport.value()->last_error());
      return 1;
    }
  }
  const char* report = std::getenv("I2A_SIM_REPORT");
  if (report != nullptr && std::strcmp(report, "1") == 0 && sim.batches() > 0) {
    std::fprintf(stderr, "I2A-VM-BENCH sim motors reply per wake-up: %lld wake-ups, mean %.1f us, max %.1f us\n",
                 static_cast<long long>(sim.batches()),
                 static_cast<double>(sim.batch_busy_ns()) / static_cast<double>(sim.batches()) / 1e3,
                 static_cast<double>(sim.max_batch_busy_ns()) / 1e3);
  }
  for (size_t i = 0; i < sim.motor_count(); ++i) {
    std::printf("sim-motors: motor %zu: %u frames, %u MIT commands, enabled %d\n", i, sim.motor(i).frames,
                sim.motor(i).mit_commands, sim.motor(i).enabled ? 1 : 0);
  }
  return 0;
}
