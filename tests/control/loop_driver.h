// Drives a ControlLoop on the simulator in one thread, tick by tick: a
// script runs before each tick (it plays the inference side: submits
// chunks, beats the heartbeat), the commands are recorded for the
// controller's finite-difference check (tests/motion/tick_check.h).
#pragma once

#include <functional>
#include <vector>

#include "control/control_loop.h"
#include "targets/sim/sim_target.h"

namespace i2a::control::testing {

class ScriptedLoop final : public targets::TickHandler {
 public:
  using Script = std::function<void(int64_t tick, const targets::RobotState& state)>;
  ScriptedLoop(ControlLoop& loop, Script script, int64_t max_ticks)
      : loop_(loop), script_(std::move(script)), max_ticks_(max_ticks) {}

  targets::JointCommand on_tick(const targets::RobotState& state, int elapsed) noexcept override {
    tick_ += elapsed;
    states.push_back(state);
    if (script_) script_(tick_, state);
    targets::JointCommand c = loop_.on_tick(state, elapsed);
    commands.push_back(c.q);
    elapsed_ticks.push_back(elapsed);
    if (tick_ >= max_ticks_) c.motion_finished = true;
    return c;
  }
  int64_t tick() const { return tick_; }

  std::vector<robot::JointVector> commands;
  std::vector<int> elapsed_ticks;
  std::vector<targets::RobotState> states;

 private:
  ControlLoop& loop_;
  Script script_;
  int64_t max_ticks_;
  int64_t tick_ = 0;
};

}  // namespace i2a::control::testing
