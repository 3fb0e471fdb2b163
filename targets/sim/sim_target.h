// SimTarget: a simulated Franka Panda / FR3 behaving like the robot's
// controller at 1 kHz, the default target and the loop's test bench.
//
// Tracking is ideal (the measured q is the last accepted command), the
// rules are the controller's: each command's velocity, acceleration and
// jerk (backward differences over the elapsed ticks) must stay within the
// robot's own limits (motion/joint_limits.h: controller_*), the position
// within the model's joint range (robot/arm_model.h), the first
// command of a motion must equal the measured q, missed ticks carry the
// last command on with constant acceleration (libfranka: "FCI assumes a
// constant acceleration model") and the next command is checked against
// that, and max_missed_ticks consecutive missed ticks stop the motion. A violation
// stops the motion, is reported with libfranka's error name, and leaves the
// robot in the error state until recover() (as a reflex does). The state
// is libfranka-like; O_T_EE is the TCP pose from the model's kinematics
// (robot/arm_kinematics.h).
//
// Pacing: with a TickPacer (control/'s clock_nanosleep pacer) the sim runs
// in real time and missed ticks are the pacer's; without one it runs as
// fast as the handler returns, one tick per call, and tests inject missed
// ticks with the pacer. No allocation, lock or system call in run() other
// than the pacer's.
#pragma once

#include <array>
#include <cstdint>

#include "robot/franka_model.h"
#include "robot/joint_types.h"
#include "targets/common/robot_target.h"

namespace i2a::targets {

struct SimConfig {
  robot::ArmModel model = robot::panda_arm();  // or a CAN arm's (tests)
  robot::JointVector initial_q = robot::kReadyPose;
  TickPacer* pacer = nullptr;        // nullptr: one tick per handler call, no waiting
  int max_missed_ticks = 20;         // consecutive; this many is communication_constraints_violation
  double start_pose_tolerance = 1e-9;  // rad, first command vs the measured q
  double gripper_initial_width = 0.08;
};

// What the last motion ended with, for tests and reports.
struct SimMotionReport {
  TargetError error = TargetError::kNone;
  int joint = -1;        // 0-based joint of a limit error, -1 otherwise
  double value = 0.0;    // the offending velocity / acceleration / jerk / position
  double limit = 0.0;    // the limit it broke
  int64_t ticks = 0;     // ticks of the motion
  int64_t missed_ticks = 0;
};

class SimTarget final : public RobotTarget {
 public:
  explicit SimTarget(const SimConfig& config);

  const robot::ArmModel& model() const noexcept override { return config_.model; }
  TargetError read_once(RobotState* state) noexcept override;
  TargetError run(TickHandler& handler) noexcept override;
  TargetError recover() noexcept override;
  TargetError gripper(const GripperCommand& command) noexcept override;

  const SimMotionReport& last_motion() const noexcept { return report_; }
  double gripper_width() const noexcept { return gripper_width_; }
  bool gripper_holding() const noexcept { return gripper_holding_; }
  // Places the arm (between motions; tests and set-up only).
  void set_joint_positions(const robot::JointVector& q) noexcept;

 private:
  void fill_state(RobotState* state) const noexcept;
  TargetError check_command(const robot::JointVector& q_c, int elapsed, bool first) noexcept;
  void note_ticks(int elapsed) noexcept;

  SimConfig config_;
  robot::JointVector q_{}, dq_{};              // measured
  robot::JointVector q_d_{}, dq_d_{}, ddq_d_{};  // last accepted command and its differences
  double time_ = 0.0;
  TargetError error_state_ = TargetError::kNone;
  SimMotionReport report_;
  std::array<uint8_t, 100> received_{};  // last 100 ticks: 1 = command arrived
  int received_index_ = 0, received_count_ = 0;
  double gripper_width_ = 0.08;
  bool gripper_holding_ = false;
};

}  // namespace i2a::targets
