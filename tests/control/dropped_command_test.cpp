// Commands the robot drops. Over the FCI a command that arrives after the
// robot sent its next state is lost: the robot carries the command before
// it on (constant acceleration) and the next state's q_d, dq_d, ddq_d say
// so, while the state itself comes on time (elapsed 1). A loop that takes
// its own command as applied limits its next one against the wrong
// history; after a stall, while the guard clamps every command at the
// acceleration limit, that breaks the limit on the real robot (seen over
// the simulated FCI: docs/control.md). Here a driver between the simulator
// and the loop replaces the loop's command by the carried-on one on chosen
// ticks, exactly what the robot holds after a drop; the simulator checks
// every command it applies with the controller's rules.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <set>
#include <string>
#include <vector>

#include "control/chunk_planner.h"
#include "control/control_loop.h"
#include "motion/rate_limit.h"
#include "robot/franka_model.h"
#include "targets/sim/sim_target.h"
#include "tests/motion/tick_check.h"

namespace i2a::control {
namespace {

using robot::JointVector;
using robot::kArmDof;
using robot::RobotModel;

// Plays the inference side (one keypose chunk, heartbeats) and drops the
// loop's command on the ticks in `drops`: the simulator then receives what
// the robot carries on from its state, which is what it applies after a
// lost command.
// On the ticks in `corrupt` it hands the loop a state with one desired
// value made non-finite instead (q_d, dq_d, ddq_d in turn).
class DroppingDriver final : public targets::TickHandler {
 public:
  DroppingDriver(ControlLoop& loop, ChunkPlanner& planner, const JointVector& goal, std::set<int64_t> drops,
                 std::set<int64_t> corrupt = {})
      : loop_(loop), planner_(planner), goal_(goal), drops_(std::move(drops)), corrupt_(std::move(corrupt)) {}

  targets::JointCommand on_tick(const targets::RobotState& state, int elapsed) noexcept override {
    tick_ += elapsed;
    loop_.heartbeat();
    const bool stale = loop_.counters().chunks_stale.load() > 0 && loop_.counters().chunks_switched.load() == 0 &&
                       loop_.chunks().size() == 0;
    if (tick_ == 5 || stale) {
      SubmitResult r;
      submitted_ok_ = submitted_ok_ && planner_.submit(std::span<const JointVector>(&goal_, 1), tick_, state.q, &r).is_ok();
    }
    if (loop_.counters().chunks_switched.load() > 0) loop_.request_finish();
    targets::RobotState seen = state;
    if (corrupt_.count(tick_) != 0) {
      const int which = static_cast<int>(tick_ % 3);
      JointVector& field = which == 0 ? seen.q_d : which == 1 ? seen.dq_d : seen.ddq_d;
      field[static_cast<size_t>(tick_ % kArmDof)] = which == 2 ? INFINITY : NAN;
      ++corrupted_;
    }
    targets::JointCommand c = loop_.on_tick(seen, elapsed);
    if (tick_ >= 20000) c.motion_finished = true;
    if (drops_.count(tick_) != 0 && !c.motion_finished) {
      const motion::CommandHistory held =
          motion::extrapolate(motion::CommandHistory{state.q_d, state.dq_d, state.ddq_d}, 1);
      c.q = held.q;
      ++dropped_;
    }
    applied.push_back(c.q);
    return c;
  }
  int64_t tick() const { return tick_; }
  int dropped() const { return dropped_; }
  int corrupted() const { return corrupted_; }
  bool submitted_ok() const { return submitted_ok_; }

  std::vector<JointVector> applied;  // what the robot applied, tick by tick

 private:
  ControlLoop& loop_;
  ChunkPlanner& planner_;
  JointVector goal_;
  std::set<int64_t> drops_, corrupt_;
  int64_t tick_ = 0;
  int dropped_ = 0, corrupted_ = 0;
  bool submitted_ok_ = true;
};

class OneGapPacer final : public targets::TickPacer {
 public:
  int at = 0, length = 1, calls = 0;
  int wait_next_tick() noexcept override { return ++calls == at ? length : 1; }
};

double max_abs_diff(const JointVector& a, const JointVector& b) {
  double m = 0.0;
  for (int j = 0; j < kArmDof; ++j) m = std::max(m, std::abs(a[j] - b[j]));
  return m;
}

JointVector goal_for(const robot::ArmModel&) {
  JointVector goal = robot::kReadyPose;
  goal[0] += 0.4;
  goal[1] -= 0.3;
  goal[3] += 0.5;
  goal[5] += 0.2;
  return goal;
}

struct RunResult {
  targets::TargetError error = targets::TargetError::kNone;
  int dropped = 0;
  int64_t counted = 0, limited = 0;
  bool finished_at_goal = false;
  motion::testing::TickCheck check;
};

// One keypose motion: a gap of `gap` missed ticks at pacer call `gap_at`
// (0: none), then the commands of `drops` (ticks) lost.
RunResult run(const robot::ArmModel& model, int gap_at, int gap, const std::set<int64_t>& drops) {
  OneGapPacer pacer;
  pacer.at = gap_at;
  pacer.length = gap;
  targets::SimConfig sim_config;
  sim_config.model = model;
  sim_config.pacer = gap_at > 0 ? &pacer : nullptr;
  targets::SimTarget sim(sim_config);
  ControlLoop loop(LoopConfig{model});
  ChunkPlanner planner(loop, PlannerConfig{model});
  const JointVector goal = goal_for(model);
  DroppingDriver driver(loop, planner, goal, drops);
  RunResult out;
  out.error = sim.run(driver);
  EXPECT_TRUE(driver.submitted_ok());
  out.dropped = driver.dropped();
  out.counted = loop.counters().dropped_commands.load();
  out.limited = loop.counters().limit_interventions.load();
  out.finished_at_goal = driver.tick() < 20000 && !driver.applied.empty() &&
                         max_abs_diff(driver.applied.back(), goal) < 1e-12 && driver.applied.size() >= 3 &&
                         driver.applied[driver.applied.size() - 2] == driver.applied.back();
  // Missed ticks carry the command on (not in `applied`); the finite
  // differences are checked only for runs without a gap, the simulator
  // checks every run (it knows the carried-on commands).
  if (gap_at == 0) out.check = motion::testing::check_ticks(model, driver.applied);
  return out;
}

// Single drops anywhere in a motion: each is seen in the next state, the
// loop rejoins the path from what the robot holds, every applied command
// is inside the controller's limits and the motion ends at the goal at rest.
TEST(DroppedCommands, SingleDropsAnywhereInAKeyposeAreRiddenOut) {
  for (const robot::ArmModel& model : {robot::panda_arm(), robot::fr3_arm()}) {
    SCOPED_TRACE(model.name_cstr());
    int runs = 0, seen = 0;
    for (int64_t at = 30; at < 1400; at += 7) {
      SCOPED_TRACE("drop at tick " + std::to_string(at));
      const RunResult r = run(model, 0, 1, {at, at + 1 + at % 5});
      ASSERT_EQ(r.error, targets::TargetError::kNone) << targets::target_error_name(r.error);
      // The guard may hold a command at a limit exactly (ratio 1 up to rounding).
      ASSERT_TRUE(r.check.finite && r.check.velocity <= 1.0 + 1e-9 && r.check.acceleration <= 1.0 + 1e-9 &&
                  r.check.jerk <= 1.0 + 1e-9)
          << r.check.describe();
      ASSERT_TRUE(r.finished_at_goal);
      ASSERT_LE(r.counted, r.dropped);  // a drop at rest changes nothing and is not seen
      seen += static_cast<int>(r.counted);
      ++runs;
    }
    // A drop in a phase of constant acceleration is invisible: the robot
    // carries on exactly what the loop would have sent (up to rounding).
    EXPECT_GT(seen, 0);
    std::printf("%s: %d runs, %d dropped commands seen in the state\n", model.name_cstr(), runs, seen);
  }
}

// The case seen over the FCI: a stall, then while the loop rejoins the
// path (the guard clamping commands at the acceleration limit) commands are
// lost. The robot must never see a limit broken.
TEST(DroppedCommands, DropsWhileRejoiningAfterAStallBreakNoLimit) {
  for (const robot::ArmModel& model : {robot::panda_arm(), robot::fr3_arm()}) {
    SCOPED_TRACE(model.name_cstr());
    int runs = 0, gapped = 0, limited_runs = 0;
    for (int gap : {4, 7, 12}) {
      for (int at = 40; at < 1400; at += 11) {
        SCOPED_TRACE("gap of " + std::to_string(gap) + " at call " + std::to_string(at));
        // The pacer counts calls (ticks that happen); drops are by tick
        // number, which the gap moves on by gap - 1.
        const int64_t t = at + gap - 1;
        const RunResult r = run(model, at, gap, {t + 1, t + 3, t + 4, t + 9, t + 20});
        ++runs;
        ASSERT_EQ(r.error, targets::TargetError::kNone) << targets::target_error_name(r.error);
        ASSERT_TRUE(r.finished_at_goal);
        if (r.counted > 0) ++gapped;
        if (r.limited > 0) ++limited_runs;
      }
    }
    EXPECT_GT(gapped, 80) << "drops seen inside the motion";
    EXPECT_GT(limited_runs, 10) << "the hard case (the guard active around the drops) must be covered";
    std::printf("%s: %d runs, %d with drops seen, %d with the guard active\n", model.name_cstr(), runs,
                gapped, limited_runs);
  }
}

// A state whose desired values are not finite (a corrupt packet, a driver
// bug) is not believed: the loop keeps its own model of what the robot
// holds, so its commands are those of a clean run, bit for bit, and no
// dropped command is counted.
TEST(DroppedCommands, AStateWithNonFiniteDesiredValuesIsNotBelieved) {
  const robot::ArmModel model = robot::panda_arm();
  auto run_with = [&](const std::set<int64_t>& corrupt, int* corrupted, int64_t* counted) {
    targets::SimConfig sim_config;
    sim_config.model = model;
    targets::SimTarget sim(sim_config);
    ControlLoop loop(LoopConfig{model});
    ChunkPlanner planner(loop, PlannerConfig{model});
    DroppingDriver driver(loop, planner, goal_for(model), {}, corrupt);
    EXPECT_EQ(sim.run(driver), targets::TargetError::kNone);
    EXPECT_TRUE(driver.submitted_ok());
    *corrupted = driver.corrupted();
    *counted = loop.counters().dropped_commands.load();
    return driver.applied;
  };
  int clean_corrupted = 0, corrupted = 0;
  int64_t clean_counted = 0, counted = 0;
  const std::vector<JointVector> clean = run_with({}, &clean_corrupted, &clean_counted);
  std::set<int64_t> ticks;
  for (int64_t t = 3; t < 1500; t += 7) ticks.insert(t);
  const std::vector<JointVector> with_bad_states = run_with(ticks, &corrupted, &counted);
  EXPECT_GT(corrupted, 50);  // the motion takes about 470 ticks
  EXPECT_EQ(counted, 0) << "a non-finite state must not count as a dropped command";
  ASSERT_EQ(with_bad_states.size(), clean.size());
  for (size_t k = 0; k < clean.size(); ++k) ASSERT_EQ(with_bad_states[k], clean[k]) << "tick " << k;
  ASSERT_GE(clean.size(), 2u);
  EXPECT_LT(max_abs_diff(clean.back(), goal_for(model)), 1e-12);
}

}  // namespace
}  // namespace i2a::control
