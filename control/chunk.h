// Chunk: what the inference side hands to the 1 kHz loop. A chunk is a
// collision-checked, timed joint-space path (motion/path_trajectory.h) plus
// where it joins the motion the loop is running, the time stamp of the
// observation it was predicted from, and the gripper actions along it.
//
// Switch rule (control/control_loop.h): the planner computed the path's
// start from the running trajectory `based_on` at tick `switch_tick`, so
// the loop switches exactly at that tick, and only if `based_on` is still
// what it runs. Missed ticks that jump over the switch tick do not void
// the chunk: the loop takes it at the first tick after the gap (it
// continues the running trajectory there) and rejoins it from the
// carried-on command. A chunk the loop sees only after a tick at or past
// its switch tick has run is stale and dropped (the planner re-plans from
// the newer state).
//
// When the running motion cannot blend into the new path (too fast for
// it), the planner asks for a stop first: at brake_tick the loop replaces
// the rest of the running trajectory by its quickest stop (the same
// computation the planner did, so the same bits), and the chunk starts at
// rest where that stop ends, at switch_tick.
#pragma once

#include <array>
#include <cstdint>

#include "motion/path_trajectory.h"
#include "targets/common/robot_target.h"

namespace i2a::control {

// A gripper action fires when the path parameter passes at_s.
struct GripperAction {
  double at_s = 0.0;
  targets::GripperCommand command;
};

// The finger opening (m) a gripper command leaves: a move its width, a
// grasp the object's width, homing fully open, stop where the fingers are.
double gripper_opening_after(const targets::GripperCommand& command, double opening) noexcept;

struct Chunk {
  static constexpr int kMaxGripperActions = 8;
  uint64_t id = 0;            // > 0, increasing
  uint64_t based_on = 0;      // id of the trajectory the start was taken from (0: the hold at rest)
  int64_t switch_tick = 0;    // loop tick at which the chunk takes over
  int64_t brake_tick = -1;    // >= 0: stop the running trajectory at this tick first
  int64_t observation_tick = 0;  // loop tick of the observation it was predicted from
  motion::PathTrajectory trajectory;
  int gripper_count = 0;
  std::array<GripperAction, kMaxGripperActions> gripper{};
};

}  // namespace i2a::control
