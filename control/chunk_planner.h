// ChunkPlanner: the inference side of the handoff. It turns a policy's
// prediction (a keypose, L = 1, or a trajectory of L waypoints) into a
// checked, timed chunk that joins the loop's running motion, and
// publishes it without ever making the loop wait.
//
// submit():
//   1. reads the loop's status (tick, trajectory being followed);
//   2. picks the switch tick, lead_ticks ahead (time to check and hand
//      over), and the running trajectory's exact state there (the planner
//      keeps a copy of every chunk it published, so the state is the one
//      the loop will have, bit for bit);
//   3. drops what the arm has already passed: the prediction is anchored
//      at the observed joint position; the part of the polyline
//      observed_q -> waypoints before the point closest to the switch
//      state is dropped (no delay estimate: a slow first inference or a
//      lagging arm only shifts where the chunk is joined);
//   4. builds the path from the switch state (motion/blend_start.h: no
//      step in velocity or acceleration), lets the verifier (the collision
//      check) see exactly that path, and times it; if the motion cannot
//      blend into it (too fast for the new path), the loop is asked to
//      stop the running trajectory at the switch tick (its quickest stop
//      on its own path) and the chunk starts at rest where that stop ends;
//   5. publishes it (the mailbox holds it until the switch tick).
// Not real-time (it allocates error messages); one thread.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "common/status.h"
#include "control/control_loop.h"
#include "motion/joint_path.h"

namespace i2a::control {

// A gripper command attached to a waypoint of the path (-1: at its start,
// before moving: the commands of waypoints dropped as passed).
struct WaypointGripper {
  int waypoint = -1;
  targets::GripperCommand command;
};

// The collision check's view: verifies the exact path the loop will follow
// (from the switch state, so the blend from a moving start is part of it),
// with the finger opening it starts with (what the gripper commands fired
// before the switch leave, control/chunk.h gripper_opening_after) and the
// gripper commands along it, in waypoint order. An error rejects the chunk
// (control/safety_path_verifier.h: the collision check of safety/).
class PathVerifier {
 public:
  virtual Status verify(const motion::JointPath& path, double start_opening,
                        std::span<const WaypointGripper> gripper) = 0;

 protected:
  ~PathVerifier() = default;
};

struct PlannerConfig {
  robot::ArmModel model = robot::panda_arm();
  int64_t lead_ticks = 20;             // switch this far after the status read
  double limit_scale = motion::PathTrajectory::kDefaultLimitScale;
  int64_t publish_timeout_ticks = 1000;  // how long to wait for a free mailbox slot
  // A chunk the verifier rejects while the arm moves: ask the loop to stop
  // (its quickest stop on the running, checked path) before submit returns.
  bool brake_on_rejection = true;
  // Speed limits per window of each chunk's path (motion/path_trajectory.h;
  // 1: one limit per chunk). Off by default: in the loop tests faster
  // chunks blend less often into their successors (docs/control.md).
  int speed_windows = 1;
};

struct SubmitResult {
  uint64_t id = 0;          // 0: nothing published (the arm is already there)
  int64_t switch_tick = 0;
  bool blended = false;     // joined a moving trajectory (false: started at rest)
  bool stop_first = false;  // the running trajectory is stopped first (could not blend)
  bool rejected = false;    // the verifier refused the chunk (braked if moving and brake_on_rejection)
  int dropped_waypoints = 0;
};

class ChunkPlanner {
 public:
  ChunkPlanner(ControlLoop& loop, const PlannerConfig& config, PathVerifier* verifier = nullptr)
      : loop_(loop), config_(config), verifier_(verifier) {}

  // `observation_tick` / `observed_q`: when and where the arm was in the
  // observation the prediction came from. Gripper actions are attached to
  // waypoints by index (after dropping, those of dropped waypoints fire at
  // the start).
  Status submit(std::span<const robot::JointVector> waypoints, int64_t observation_tick,
                const robot::JointVector& observed_q, SubmitResult* result,
                std::span<const std::pair<int, targets::GripperCommand>> gripper = {});

 private:
  const Chunk* find(uint64_t id) const;
  Status build(const motion::TrajectorySample& start, double start_opening, uint64_t based_on, int64_t switch_tick,
               std::span<const robot::JointVector> waypoints, int first_kept,
               std::span<const std::pair<int, targets::GripperCommand>> gripper, Chunk* out);
  // The opening when a chunk takes over at switch_tick from `base` (its
  // actions from `fired` on that the path passes before the switch still fire).
  static double opening_at_switch(const motion::PathTrajectory& base, const Chunk& actions, int64_t base_start_tick,
                                  int fired, double opening, int64_t switch_tick);

  ControlLoop& loop_;
  PlannerConfig config_;
  PathVerifier* verifier_;
  uint64_t next_id_ = 1;
  // Copies of the chunks published lately (the loop runs one of them).
  static constexpr int kHistory = 4;
  std::array<Chunk, kHistory> history_{};
};

// Index of the first waypoint not yet passed from `q` along the polyline
// observed_q -> waypoints (exposed for tests).
int first_unpassed_waypoint(const robot::JointVector& observed_q, std::span<const robot::JointVector> waypoints,
                            const robot::JointVector& q);

}  // namespace i2a::control
