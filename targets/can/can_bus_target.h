// A CanRobotTarget on a real (v)CAN interface together with the bus it runs
// on: what `i2a move --target can` opens. The bus is checked and opened as
// open_arm_bus does (controller state and bitrate through libsocketcan,
// every data frame and error class delivered), then the motors are enabled.
//
// When the object goes, the motors are not disabled: they hold their last
// command (an arm whose motors let go falls under gravity), unless their
// own CAN timeout register is set; call target().shut_down() for the
// orderly stop (zero velocity, then disable).
#pragma once

#include <memory>

#include "common/status.h"
#include "targets/can/arm_config.h"
#include "targets/can/can_robot_target.h"
#include "targets/can/socketcan_transport.h"

namespace i2a::can {

struct CanBusTargetOptions {
  // nullptr: one tick per handler call (tests); the CLI passes its 1 kHz
  // MonotonicPacer. Borrowed, outlives the target.
  targets::TickPacer* pacer = nullptr;
  // Consecutive missed ticks that stop the motion (as the FCI's 20); an
  // emulated test host raises it.
  int max_missed_ticks = 20;
};

class CanBusTarget {
 public:
  static Result<std::unique_ptr<CanBusTarget>> open(const ArmConfig& config, const CanBusTargetOptions& options);

  CanRobotTarget& target() noexcept { return *target_; }
  const ArmConfig& config() const noexcept { return config_; }

 private:
  CanBusTarget() = default;
  ArmConfig config_;
  std::unique_ptr<SocketCanTransport> bus_;   // declared first: outlives the target
  std::unique_ptr<CanRobotTarget> target_;
};

}  // namespace i2a::can
