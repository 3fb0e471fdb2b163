// Test support: plays the inference side of the 1 kHz loop for the CAN
// target tests. Before each tick a heartbeat; at the 5th call one keypose
// (with, optionally, a gripper close to 2 cm at its start) submitted at the
// loop's tick; every command the loop returns is kept (reserved up front:
// nothing allocated while the loop runs). The motion finishes after
// `max_calls` calls, or, with rest_calls > 0, once the command has rested
// on the goal (within 1e-9 rad: the path's end) for rest_calls calls.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "common/status.h"
#include "control/chunk_planner.h"
#include "control/control_loop.h"
#include "targets/common/robot_target.h"

namespace i2a::can::testing {

// The tests' keypose from a start q: joints 1, 2, 4 and 6 moved by 0.3,
// 0.2, 0.25 and 0.1 rad (inside OpenArm's ranges from its rest pose).
inline robot::JointVector keypose_goal_from(const robot::JointVector& q) {
  robot::JointVector g = q;
  g[0] += 0.3;
  g[1] += 0.2;
  g[3] += 0.25;
  g[5] += 0.1;
  return g;
}

struct KeyposeDriverOptions {
  int64_t max_calls = 4000;
  int64_t rest_calls = 0;      // 0: run all max_calls
  bool close_gripper = false;  // a gripper move to 2 cm at the chunk's start
};

class KeyposeDriver final : public targets::TickHandler {
 public:
  KeyposeDriver(control::ControlLoop& loop, control::ChunkPlanner& planner, robot::JointVector goal,
                KeyposeDriverOptions options)
      : loop_(loop), planner_(planner), goal_(goal), options_(options) {
    commands.reserve(static_cast<size_t>(options.max_calls) + 16);
  }

  targets::JointCommand on_tick(const targets::RobotState& state, int elapsed) noexcept override {
    ++calls_;
    loop_.heartbeat();
    if (calls_ == 5) {
      const std::pair<int, targets::GripperCommand> close{0, {targets::GripperCommand::Kind::kMove, 0.02}};
      submit_status = planner_.submit(std::span<const robot::JointVector>(&goal_, 1), loop_.status().tick, state.q,
                                      &submit_result,
                                      options_.close_gripper ? std::span<const std::pair<int, targets::GripperCommand>>(&close, 1)
                                                             : std::span<const std::pair<int, targets::GripperCommand>>());
    }
    last = state;
    targets::JointCommand c = loop_.on_tick(state, elapsed);
    if (commands.size() < commands.capacity()) commands.push_back(c.q);
    double off = 0.0;
    for (int j = 0; j < robot::kArmDof; ++j) off = std::max(off, std::fabs(c.q[j] - goal_[j]));
    at_goal_calls_ = off < 1e-9 ? at_goal_calls_ + 1 : 0;
    if (options_.rest_calls > 0 && at_goal_calls_ == options_.rest_calls && reached_call < 0) reached_call = calls_;
    if (reached_call >= 0 || calls_ >= options_.max_calls) c.motion_finished = true;
    return c;
  }

  Status submit_status;
  control::SubmitResult submit_result;
  targets::RobotState last;              // the state of the last tick
  std::vector<robot::JointVector> commands;  // every command the loop returned, in order
  int64_t reached_call = -1;             // with rest_calls: the call at which the command had rested that long

 private:
  control::ControlLoop& loop_;
  control::ChunkPlanner& planner_;
  robot::JointVector goal_;
  KeyposeDriverOptions options_;
  int64_t calls_ = 0, at_goal_calls_ = 0;
};

}  // namespace i2a::can::testing
