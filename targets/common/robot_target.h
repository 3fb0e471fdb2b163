// RobotTarget: the small interface every robot implements (targets/sim, the
// simulated Franka; targets/franka, libfranka; targets/can, SocketCAN arms).
//
// The form is libfranka's: run() blocks in the calling (real-time) thread
// and calls the TickHandler once per 1 ms tick with the robot state; the
// handler returns the joint position command for that tick, or finishes the
// motion. A target with a clock of its own (the Franka's FCI) paces the
// ticks itself; one without (the simulator, a CAN bus) is paced by a
// TickPacer the loop gives it (control/ owns the clock_nanosleep deadlines).
//
// Hot path rules for every implementation: on_tick, wait_next_tick and
// everything run() does between two ticks are fixed-size, allocate nothing,
// take no lock and throw nothing; errors are TargetError values named as
// libfranka names them. The gripper is slow (a grasp takes a second) and is
// commanded from a non-real-time thread.
#pragma once

#include <array>
#include <cstdint>

#include "robot/arm_model.h"
#include "robot/joint_types.h"

namespace i2a::targets {

// Errors, with libfranka's names (franka::Errors / ControlException).
enum class TargetError : uint8_t {
  kNone,
  kJointMotionGeneratorVelocityLimitsViolation,
  kJointMotionGeneratorVelocityDiscontinuity,
  kJointMotionGeneratorAccelerationDiscontinuity,
  kJointMotionGeneratorPositionLimitsViolation,
  kJointPositionMotionGeneratorStartPoseInvalid,
  kCommunicationConstraintsViolation,  // too many missed ticks in a row
  kNonFiniteCommand,                   // NaN / inf refused before sending
  kNetworkError,                       // franka::NetworkException
  kRealtimeError,                      // franka::RealtimeException (kEnforce without RT)
  kControlError,                       // any other ControlException / reflex
  kGripperError,                       // gripper command failed
  kNotConnected,
};
inline constexpr int kTargetErrorCount = static_cast<int>(TargetError::kNotConnected) + 1;

// libfranka's snake_case name ("joint_motion_generator_velocity_limits_violation").
const char* target_error_name(TargetError error) noexcept;

// libfranka-like robot state (franka::RobotState's fields of the same names).
struct RobotState {
  robot::JointVector q{};      // measured joint position, rad
  robot::JointVector dq{};     // measured joint velocity, rad/s
  robot::JointVector q_d{};    // last commanded position, rad
  robot::JointVector dq_d{};   // last commanded velocity, rad/s
  robot::JointVector ddq_d{};  // last commanded acceleration, rad/s^2
  std::array<double, 16> O_T_EE{};    // flange (end effector) pose in the base frame, column-major 4x4
  double time = 0.0;                  // robot time, s (advances 1 ms per tick)
  double control_command_success_rate = 0.0;  // fraction of the last 100 ticks whose command arrived
};

struct JointCommand {
  robot::JointVector q{};       // joint position command, rad
  bool motion_finished = false;  // libfranka's MotionFinished: this is the last command
};

// One tick: the state and how many 1 ms periods passed since the previous
// tick (1 normally; more after missed ticks; 0 on the first tick).
class TickHandler {
 public:
  virtual JointCommand on_tick(const RobotState& state, int elapsed_ticks) noexcept = 0;

 protected:
  ~TickHandler() = default;
};

// Paces a target without a clock: blocks until the next tick's deadline and
// returns how many periods elapsed since the previous return (1 normally).
class TickPacer {
 public:
  virtual int wait_next_tick() noexcept = 0;

 protected:
  ~TickPacer() = default;
};

// Gripper commands (franka::Gripper's move / grasp / homing / stop).
struct GripperCommand {
  enum class Kind : uint8_t { kNone, kMove, kGrasp, kHoming, kStop };
  Kind kind = Kind::kNone;
  double width = 0.0;   // m
  double speed = 0.05;  // m/s
  double force = 20.0;  // N (grasp)
  double epsilon_inner = 0.005, epsilon_outer = 0.005;  // m (grasp)
};

// What the robot does in a period without a command (a missed tick).
// kCarriesOn: it carries the last command on with constant acceleration
// (the Franka's FCI; the simulator models it). kHolds: it holds the last
// command (MIT-mode CAN motors keep their last position target); the loop
// then pauses its trajectory clock over the gap, so the motion resumes
// where it stopped instead of chasing a path that ran on without it.
enum class GapBehaviour : uint8_t { kCarriesOn, kHolds };

class RobotTarget {
 public:
  virtual ~RobotTarget() = default;
  // The arm's description (joint ranges, velocity / acceleration / jerk
  // limits, kinematics, collision volumes, gripper opening): the loop, the
  // planner and the collision check take everything they know about the
  // robot from it. Fixed for the target's lifetime.
  virtual const robot::ArmModel& model() const noexcept = 0;
  // How missed ticks are bridged (the loop's clock follows it). A target
  // that holds reports q_d, dq_d, ddq_d per call (one tick per call), the
  // clock the loop then runs on.
  virtual GapBehaviour gap_behaviour() const noexcept { return GapBehaviour::kCarriesOn; }
  // The current state outside a motion (not real-time).
  virtual TargetError read_once(RobotState* state) noexcept = 0;
  // Runs one joint position motion: blocks, calling handler.on_tick once
  // per tick, until a command with motion_finished or an error. The first
  // command must equal the measured q (start_pose_invalid otherwise).
  virtual TargetError run(TickHandler& handler) noexcept = 0;
  // Clears a reflex / error state; only ever called on the user's request.
  virtual TargetError recover() noexcept = 0;
  // Blocks until the gripper command completes (not real-time).
  virtual TargetError gripper(const GripperCommand& command) noexcept = 0;
};

}  // namespace i2a::targets
