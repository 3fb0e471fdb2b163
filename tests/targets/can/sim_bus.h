// Test support: an arm config and simulated motors serving the far end of a
// socketpair bus from a thread, until the arm's end is shut down. After
// finish() the simulated motors' record (last frames per motor) is stable.
#pragma once

#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <thread>

#include "targets/can/arm_config.h"
#include "targets/can/can_robot_target.h"
#include "targets/can/simulated_motors.h"
#include "targets/can/socketpair_transport.h"
#include "tests/test_paths.h"

namespace i2a::can::testing {

inline ArmConfig openarm_config() {
  auto r = read_arm_config(std::string(I2A_TEST_SOURCE_DIR) + "/fixtures/can/openarm_v10.conf");
  EXPECT_TRUE(r.is_ok()) << r.status().message();
  ArmConfig c = r.value();
  // Generous: the simulated motors share two loaded cores (and run under sanitizers).
  c.bus.reply_timeout_ns = 200000000;
  return c;
}

class SimBus {
 public:
  explicit SimBus(const ArmConfig& config, SimFault fault = {}) {
    auto pair = SocketpairTransport::create(config.bus.fd, ReceiveFilters::everything());
    EXPECT_TRUE(pair.is_ok()) << pair.status().message();
    host_ = std::move(pair.value().host);
    motors_end_ = std::move(pair.value().motors);
    sim_ = std::make_unique<SimulatedMotors>(config, motors_end_.get());
    sim_->set_fault(fault);
    thread_ = std::thread([this] {
      while (sim_->serve_until(monotonic_ns() + 5000000)) {
      }
    });
  }
  ~SimBus() { finish(); }
  SocketpairTransport* host() { return host_.get(); }
  // Closes the arm's end; the motors handle what is queued, then stop.
  const SimulatedMotors& finish() {
    if (thread_.joinable()) {
      host_->shut_down();
      thread_.join();
    }
    return *sim_;
  }

 private:
  std::unique_ptr<SocketpairTransport> host_, motors_end_;
  std::unique_ptr<SimulatedMotors> sim_;
  std::thread thread_;
};

// A CanRobotTarget on `bus`, its motors enabled; nullptr (and a test
// failure naming the reason) when it cannot be created.
inline std::unique_ptr<CanRobotTarget> make_target(SimBus& bus, const ArmConfig& config,
                                                   targets::TickPacer* pacer = nullptr, int max_missed_ticks = 20) {
  CanTargetConfig tc;
  tc.arm = config;
  tc.transport = bus.host();
  tc.pacer = pacer;
  tc.max_missed_ticks = max_missed_ticks;
  auto target = CanRobotTarget::create(tc);
  if (!target.is_ok()) {
    ADD_FAILURE() << target.status().message();
    return nullptr;
  }
  return std::move(target.value());
}

}  // namespace i2a::can::testing
