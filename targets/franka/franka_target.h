// FrankaTarget: the RobotTarget interface over libfranka, for a Panda
// (libfranka 0.9.x) or an FR3 (0.13.x); the same source builds against both.
//
//   - run(): franka::Robot::control with a JointPositions callback; the
//     callback converts franka::RobotState to targets::RobotState, calls
//     the TickHandler with the ticks elapsed (period.toMSec()), and returns
//     its command, wrapped in franka::MotionFinished when it finishes.
//     libfranka's own rate limiter and low-pass filter are off: the loop
//     commands exactly the checked path and applies libfranka's limits
//     itself (control/control_loop.h); a non-finite command is refused
//     before libfranka sees it.
//   - RtMode: kEnforce is franka::RealtimeConfig::kEnforce; kTry and kOff
//     are kIgnore (libfranka has no "try").
//   - Errors: franka::ControlException -> the libfranka error it names
//     (joint_motion_generator_velocity_limits_violation, ...; the reflex
//     names are in its message), NetworkException -> kNetworkError,
//     RealtimeException -> kRealtimeError, anything else -> kControlError.
//     The message is kept for the report (last_error_message()).
//   - recover(): franka::Robot::automaticErrorRecovery, only when called
//     (the user asks for it; nothing recovers on its own).
//   - gripper(): franka::Gripper on the same host, when enabled.
// Built only with -DI2A_WITH_LIBFRANKA=ON (CMake finds Franka).
#pragma once

#include <memory>
#include <string>

#include "common/status.h"
#include "control/realtime_setup.h"
#include "robot/franka_model.h"
#include "targets/common/robot_target.h"

namespace franka {
class Robot;
class Gripper;
}  // namespace franka

namespace i2a::targets {

struct FrankaConfig {
  std::string host;  // the robot's FCI address
  robot::RobotModel model = robot::RobotModel::kPanda;
  control::RtMode rt = control::RtMode::kEnforce;
  bool with_gripper = true;
};

class FrankaTarget final : public RobotTarget {
 public:
  // Connects (not real-time); errors name the host and libfranka's message.
  static Status connect(const FrankaConfig& config, std::unique_ptr<FrankaTarget>* out);
  ~FrankaTarget() override;

  const robot::ArmModel& model() const noexcept override { return robot::franka_arm(config_.model); }
  TargetError read_once(RobotState* state) noexcept override;
  TargetError run(TickHandler& handler) noexcept override;
  TargetError recover() noexcept override;
  TargetError gripper(const GripperCommand& command) noexcept override;

  const std::string& last_error_message() const noexcept { return last_error_; }

  // The libfranka error a ControlException message names (exposed for tests).
  static TargetError classify_control_error(const std::string& message) noexcept;

 private:
  explicit FrankaTarget(const FrankaConfig& config);

  FrankaConfig config_;
  std::unique_ptr<franka::Robot> robot_;
  std::unique_ptr<franka::Gripper> gripper_;
  std::string last_error_;
};

}  // namespace i2a::targets
