// JointMove: one joint motion on a robot target through the project's own
// 1 kHz loop, as `i2a move` drives it: ControlLoop + ChunkPlanner (with the
// collision check when a PathVerifier is given) + the target's run() on a
// real-time thread; the goal becomes a keypose chunk from the measured
// state (a straight joint-space segment, jerk-limited, inside the model's
// limits), and the motion finishes at rest at the goal.
//
// Threads: the calling thread plays the inference side (plans, beats the
// heartbeat every 10 ms, waits); a real-time thread (setup_realtime with
// the given mode, then the pacer, if any, and target.run) runs the loop.
// A motion that has not finished within timeout_s is braked (the loop's
// quickest stop) and then finished. After the stop, the report copies the
// loop's last ticks (the error report: written after the stop, never
// during it). Not real-time itself; allocates.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/status.h"
#include "control/chunk_planner.h"
#include "control/monotonic_pacer.h"
#include "control/realtime_setup.h"
#include "control/tick_log.h"
#include "targets/common/robot_target.h"

namespace i2a::control {

struct JointMoveOptions {
  robot::JointVector goal{};
  RtMode rt = RtMode::kTry;
  int cpu = -1;       // the real-time thread's CPU (-1: leave it)
  int priority = 80;  // SCHED_FIFO priority
  PathVerifier* verifier = nullptr;  // the collision check of the path (nullptr: none)
  MonotonicPacer* pacer = nullptr;   // started on the real-time thread (targets without a clock)
  double gripper_opening = robot::kMaxGripperOpening;  // m, for the check's start state
  double timeout_s = 60.0;
  int report_ticks = 2048;  // how many of the last ticks the report keeps
  int speed_windows = 1;    // PlannerConfig::speed_windows
};

struct JointMoveReport {
  Status status;                  // ok, or what went wrong (names the target error or the check's verdict)
  targets::TargetError error = targets::TargetError::kNone;  // the target's, if it stopped on one
  bool rejected = false;          // the collision check refused the path: nothing moved
  bool timed_out = false;
  robot::JointVector start_q{}, final_q{};  // measured before and after (final: start if unreadable)
  int64_t ticks = 0, missed_ticks = 0, limit_interventions = 0, brakes = 0;
  std::vector<TickRecord> last_ticks;  // oldest first
};

JointMoveReport run_joint_move(targets::RobotTarget& target, const JointMoveOptions& options);

}  // namespace i2a::control
