// CanRobotTarget: a 7-joint CAN motor arm (+ gripper motor) behind the same
// RobotTarget interface as targets/sim and targets/franka, so the 1 kHz
// control loop and the policy drive it unchanged.
//
// Each tick of run(): pace (TickPacer, or one tick per handler call), hand
// the handler the state of the last bus exchange, check its joint position
// command the way the Franka controller would (finite, first command equal
// to the measured q, joint limits of the config, velocity of the backward
// difference within max_velocity) and send it as an MIT command (position,
// the difference's velocity, the config's kp/kd, no feed-forward), collecting
// every motor's feedback (CanArm::cycle). Any violation or bad bus condition
// stops the arm safely (zero velocity, then disable) and ends the motion with
// libfranka's error name; last_fault() keeps the bus-level cause. recover()
// re-enables the motors.
//
// The gripper motor is commanded in every exchange: gripper() (a non-real-
// time thread) sets its target and waits; during a motion run() moves it
// there at the requested speed; outside one, gripper() runs the exchanges
// itself, holding the arm where it is. Width is linear in the motor angle
// (open_rad at max_width_m, closed_rad at 0).
//
// run() allocates nothing, takes no lock and makes no system call besides
// the bus's and the pacer's.
#pragma once

#include <atomic>
#include <memory>

#include "common/status.h"
#include "targets/can/can_arm.h"
#include "targets/common/robot_target.h"

namespace i2a::can {

struct CanTargetConfig {
  ArmConfig arm;                       // joint_count must be 7 (robot::kArmDof)
  CanTransport* transport = nullptr;   // borrowed, outlives the target
  targets::TickPacer* pacer = nullptr; // nullptr: one tick per handler call
  int max_missed_ticks = 20;           // consecutive: communication_constraints_violation
  double start_pose_tolerance = 2e-3;  // rad; the feedback is quantised (~0.4 mrad per step)
};

class CanRobotTarget final : public targets::RobotTarget {
 public:
  // Validates the config and enables the motors (reads the initial state).
  static Result<std::unique_ptr<CanRobotTarget>> create(const CanTargetConfig& config);

  // The arm's own description (can_arm_model.h): its joint ranges, limits,
  // chain and spheres from the config.
  const robot::ArmModel& model() const noexcept override { return model_; }
  // The motors hold their last MIT command over a missed tick.
  targets::GapBehaviour gap_behaviour() const noexcept override { return targets::GapBehaviour::kHolds; }
  targets::TargetError read_once(targets::RobotState* state) noexcept override;
  targets::TargetError run(targets::TickHandler& handler) noexcept override;
  targets::TargetError recover() noexcept override;
  targets::TargetError gripper(const targets::GripperCommand& command) noexcept override;

  const BusFault& last_fault() const noexcept { return arm_->fault(); }
  const CanArmState& last_bus_state() const noexcept { return arm_->last_state(); }
  double gripper_width() const noexcept;
  int64_t missed_ticks() const noexcept { return missed_ticks_; }
  // Orderly end: zero velocity, then disable.
  void shut_down() noexcept { arm_->disable(); }

 private:
  explicit CanRobotTarget(const CanTargetConfig& config);
  void fill_state(targets::RobotState* state) const noexcept;
  // One exchange with the arm at q (joint side), gripper stepping towards its target.
  bool exchange(const robot::JointVector& q, const robot::JointVector& dq, double dt) noexcept;
  targets::TargetError stop_with(targets::TargetError error) noexcept;
  targets::TargetError bus_error() const noexcept;
  double width_to_angle(double width) const noexcept;

  CanTargetConfig config_;
  robot::ArmModel model_{};
  std::unique_ptr<CanArm> arm_;
  CanArmState bus_;
  robot::JointVector q_d_{}, dq_d_{}, ddq_d_{};
  double time_ = 0.0;
  int64_t missed_ticks_ = 0;
  std::atomic<targets::TargetError> error_state_{targets::TargetError::kNone};  // read by the gripper thread
  std::array<uint8_t, 100> received_{};
  int received_index_ = 0, received_count_ = 100;
  // Gripper: target angle and speed (rad/s) set by gripper(), commanded angle stepped by the bus owner.
  std::atomic<double> gripper_target_{0.0}, gripper_speed_{0.0};
  std::atomic<double> gripper_measured_{0.0};
  std::atomic<double> gripper_command_{0.0};
  std::atomic<bool> running_{false};
  std::atomic<bool> bus_busy_{false};
};

}  // namespace i2a::can
