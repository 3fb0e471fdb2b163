// SafetyPathVerifier: the collision check of safety/ as the planner's
// PathVerifier (control/chunk_planner.h). The planner builds the path from
// the running trajectory's state at the switch tick; this checks that very
// JointPath (ChunkChecker::check_path: the same densification and per-state
// checks as a chunk of TCP poses), with the gripper commands attached to
// its waypoints as the check's events:
//   move to a width wider than the fingers are -> open (checked on the way
//   out, releases a held object); homing -> open fully (the checked arm's
//   max_gripper_opening); grasp, or a move
//   narrower -> close (the fingers stop on the object; the opening is kept);
//   stop -> nothing.
// A rejection is an error naming the verdict (safety/verdict.h), and the
// verdict is kept for the caller's report. Runs on the planner's thread,
// never in the 1 kHz loop (FCL allocates). Separate library
// (i2a_control_safety) so the loop itself does not link FCL.
#pragma once

#include <span>

#include "control/chunk_planner.h"
#include "robot/franka_model.h"
#include "safety/chunk_check.h"

namespace i2a::control {

class SafetyPathVerifier final : public PathVerifier {
 public:
  // `checker` (and its scene) must outlive the verifier; `start_path_speed`
  // is not known here, so reported failure times are those of a start at rest.
  explicit SafetyPathVerifier(safety::ChunkChecker& checker) : checker_(checker) {}

  Status verify(const motion::JointPath& path, double start_opening, std::span<const WaypointGripper> gripper) override;

  const safety::Verdict& last_verdict() const { return last_; }
  int paths_checked() const { return checked_; }

 private:
  safety::ChunkChecker& checker_;
  safety::Verdict last_;
  int checked_ = 0;
};

// The check's events for the planner's gripper commands (exposed for tests);
// homing opens to `max_opening`. Returns how many were written to `out` (at
// most out.size()).
size_t gripper_events(std::span<const WaypointGripper> gripper, std::span<safety::GripperEvent> out,
                      double max_opening = robot::kMaxGripperOpening);

}  // namespace i2a::control
