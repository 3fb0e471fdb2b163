// The loop on the simulator: keypose (L = 1) and trajectory (L > 1) chunks,
// chunk switches without a step in velocity or acceleration (also with
// stale chunks, stale observations and a slow first inference), the
// watchdog's stop inside the limits, the hold when a chunk runs out, the
// error report after a stop, gripper actions. Every run is checked by the
// controller's own finite differences (tests/motion/tick_check.h) and by
// the simulator accepting every command. Seeds are printed on failure.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <fstream>
#include <string>

#include "common/splitmix64.h"
#include "control/chunk_planner.h"
#include "control/control_loop.h"
#include "robot/franka_model.h"
#include "targets/sim/sim_target.h"
#include "tests/control/loop_driver.h"
#include "tests/motion/tick_check.h"

namespace i2a::control {
namespace {

using robot::JointVector;
using robot::kArmDof;
using robot::RobotModel;
using testing::ScriptedLoop;

JointVector offset(const JointVector& q, double d0, double d1 = 0, double d3 = 0, double d5 = 0) {
  JointVector out = q;
  out[0] += d0;
  out[1] += d1;
  out[3] += d3;
  out[5] += d5;
  return out;
}

void expect_inside(const robot::ArmModel& model, const std::vector<JointVector>& commands) {
  const auto check = motion::testing::check_ticks(model, commands);
  EXPECT_TRUE(check.inside()) << check.describe();
}

double max_abs_diff(const JointVector& a, const JointVector& b) {
  double m = 0.0;
  for (int j = 0; j < kArmDof; ++j) m = std::max(m, std::abs(a[j] - b[j]));
  return m;
}

TEST(ControlLoop, KeyposeFromRestReachesTheGoalAndHolds) {
  for (const robot::ArmModel& model : {robot::panda_arm(), robot::fr3_arm()}) {
    SCOPED_TRACE(model.name_cstr());
    targets::SimConfig sim_config;
    sim_config.model = model;
    targets::SimTarget sim(sim_config);
    ControlLoop loop(LoopConfig{model});
    ChunkPlanner planner(loop, PlannerConfig{model});
    const JointVector goal = offset(robot::kReadyPose, 0.4, -0.3, 0.5, 0.2);
    uint64_t id = 0;
    ScriptedLoop driver(loop, [&](int64_t tick, const targets::RobotState& s) {
      loop.heartbeat();
      if (tick == 5) {
        SubmitResult r;
        ASSERT_TRUE(planner.submit(std::span<const JointVector>(&goal, 1), tick, s.q, &r).is_ok());
        id = r.id;
      }
    }, 4000);
    ASSERT_EQ(sim.run(driver), targets::TargetError::kNone) << targets::target_error_name(sim.last_motion().error);
    EXPECT_NE(id, 0u);
    EXPECT_EQ(loop.counters().chunks_switched.load(), 1);
    EXPECT_EQ(loop.counters().limit_interventions.load(), 0);
    expect_inside(model, driver.commands);
    EXPECT_LT(max_abs_diff(driver.commands.back(), goal), 1e-12);
    // It holds at the goal to the end.
    EXPECT_EQ(driver.commands[driver.commands.size() - 500], driver.commands.back());
  }
}

// A policy following a smooth reference motion: every `period` ticks it
// predicts L waypoints ahead, from an observation `delay` ticks old (the
// arm's measured q then, from the simulator's state history).
struct PolicyScript {
  int64_t period = 100, first_at = 10, first_delay = 0;
  int length = 8;
  uint64_t seed = 1;
  double noise = 0.005;
  int64_t max_delay = 120;
  int submitted = 0, refused = 0, blended = 0, dropped = 0;
  std::vector<std::string> errors;

  static JointVector reference(double t) {
    JointVector q = robot::kReadyPose;
    q[0] += 0.5 * std::sin(0.8 * t);
    q[1] += 0.25 * std::sin(1.1 * t + 0.3) - 0.25 * std::sin(0.3);
    q[3] += 0.3 * std::sin(0.9 * t);
    q[5] += 0.2 * std::sin(1.3 * t);
    q[6] += 0.4 * std::sin(0.7 * t);
    return q;
  }
};

void run_policy(const robot::ArmModel& model, PolicyScript& policy, int64_t ticks, ScriptedLoop** out_driver, ControlLoop* loop,
                targets::SimTarget* sim, targets::TargetError* error) {
  ChunkPlanner planner(*loop, PlannerConfig{model});
  SplitMix64 rng(policy.seed);
  std::vector<targets::RobotState> history;
  auto script = [&](int64_t tick, const targets::RobotState& s) {
    loop->heartbeat();
    history.push_back(s);
    if (tick < policy.first_at || (tick - policy.first_at) % policy.period != 0) return;
    if (loop->chunks().size() > 0) return;  // the previous one still waits for its tick
    const int64_t delay = policy.submitted == 0 ? policy.first_delay
                                                : static_cast<int64_t>(rng.below(static_cast<size_t>(policy.max_delay)));
    const int64_t obs_tick = std::max<int64_t>(0, tick - delay);
    const JointVector observed = history[static_cast<size_t>(std::min<int64_t>(obs_tick, static_cast<int64_t>(history.size()) - 1))].q;
    std::vector<JointVector> waypoints;
    for (int i = 1; i <= policy.length; ++i) {
      JointVector q = PolicyScript::reference((static_cast<double>(obs_tick) + 150.0 * i) * 1e-3);
      for (double& x : q) x += policy.noise * (2 * rng.uniform() - 1);
      waypoints.push_back(q);
    }
    SubmitResult r;
    const Status st = planner.submit(waypoints, obs_tick, observed, &r);
    if (!st.is_ok()) {
      ++policy.refused;
      policy.errors.push_back(st.message());
    } else if (r.id != 0) {
      ++policy.submitted;
      policy.blended += r.blended ? 1 : 0;
      policy.dropped += r.dropped_waypoints;
    }
  };
  auto* driver = new ScriptedLoop(*loop, script, ticks);
  *error = sim->run(*driver);
  *out_driver = driver;
}

TEST(ControlLoop, TrajectoryChunksSwitchWithoutAStepEvenWhenStale) {
  for (const robot::ArmModel& model : {robot::panda_arm(), robot::fr3_arm()}) {
    for (uint64_t seed = 1; seed <= 3; ++seed) {
      SCOPED_TRACE(std::string(model.name_cstr()) + " seed " + std::to_string(seed));
      targets::SimConfig sim_config;
      sim_config.model = model;
      sim_config.initial_q = PolicyScript::reference(0.0);
      targets::SimTarget sim(sim_config);
      ControlLoop loop(LoopConfig{model});
      PolicyScript policy;
      policy.seed = seed;
      ScriptedLoop* driver = nullptr;
      targets::TargetError error;
      run_policy(model, policy, 6000, &driver, &loop, &sim, &error);
      std::unique_ptr<ScriptedLoop> owned(driver);
      ASSERT_EQ(error, targets::TargetError::kNone) << targets::target_error_name(error) << " joint "
                                                     << sim.last_motion().joint << " value " << sim.last_motion().value;
      EXPECT_TRUE(policy.errors.empty()) << policy.errors.front();
      EXPECT_GE(loop.counters().chunks_switched.load(), 40);
      // Joined in motion (not stopping first).
      EXPECT_GE(policy.blended, policy.submitted - 2) << policy.blended << " of " << policy.submitted;
      EXPECT_EQ(loop.counters().limit_interventions.load(), 0);
      expect_inside(model, driver->commands);
    }
  }
}

// Missed ticks mid-motion (2 to 19 in a row, as this VM's stalls): the
// controller carries the last command on with constant acceleration; the
// loop starts from there and rejoins the trajectory over 150 ms. The
// simulator checks every command against the carried-on state; the guard
// never has to step in.
TEST(ControlLoop, MissedTicksMidMotionAreRiddenOutWithoutALimitViolation) {
  class GapPacer final : public targets::TickPacer {
   public:
    int calls = 0;
    int wait_next_tick() noexcept override {
      switch (++calls) {
        case 700: return 3;
        case 1500: return 6;
        case 2300: return 13;
        case 3100: return 20;
        default: return 1;
      }
    }
  };
  for (const robot::ArmModel& model : {robot::panda_arm(), robot::fr3_arm()}) {
    SCOPED_TRACE(model.name_cstr());
    GapPacer pacer;
    targets::SimConfig sim_config;
    sim_config.model = model;
    sim_config.initial_q = PolicyScript::reference(0.0);
    sim_config.pacer = &pacer;
    targets::SimTarget sim(sim_config);
    ControlLoop loop(LoopConfig{model});
    PolicyScript policy;
    policy.period = 50;  // the script only sees ticks that happen
    ScriptedLoop* driver = nullptr;
    targets::TargetError error;
    run_policy(model, policy, 4500, &driver, &loop, &sim, &error);
    std::unique_ptr<ScriptedLoop> owned(driver);
    ASSERT_EQ(error, targets::TargetError::kNone) << targets::target_error_name(error) << " joint "
                                                   << sim.last_motion().joint << " value " << sim.last_motion().value;
    EXPECT_EQ(loop.counters().missed_ticks.load(), 2 + 5 + 12 + 19);
    EXPECT_EQ(loop.counters().rejoins.load(), 4);
    EXPECT_EQ(loop.counters().limit_interventions.load(), 0);
    EXPECT_GE(loop.counters().chunks_switched.load(), 30);
  }
}

// A gap of missed ticks anywhere in a keypose motion, also in a jerk phase
// of the planned profile where the carried-on acceleration is far from the
// trajectory's: the loop rejoins inside the limits and the motion ends only
// once the command sent is the goal at rest (not where the trajectory ends
// while the guard still holds the command back).
TEST(ControlLoop, MissedTicksAnywhereInAKeyposeEndExactlyAtTheGoalAtRest) {
  class OneGapPacer final : public targets::TickPacer {
   public:
    int at = 0, length = 1, calls = 0;
    int wait_next_tick() noexcept override { return ++calls == at ? length : 1; }
  };
  for (const robot::ArmModel& model : {robot::panda_arm(), robot::fr3_arm()}) {
    SCOPED_TRACE(model.name_cstr());
    const JointVector goal = offset(robot::kReadyPose, 0.4, -0.3, 0.5, 0.2);
    int runs = 0, gapped = 0, held_back = 0;
    for (int length : {3, 4, 7}) {
      for (int at = 20; at < 1400; at += 3) {
        SCOPED_TRACE("gap of " + std::to_string(length) + " ticks at call " + std::to_string(at));
        OneGapPacer pacer;
        pacer.at = at;
        pacer.length = length;
        targets::SimConfig sim_config;
        sim_config.model = model;
        sim_config.pacer = &pacer;
        targets::SimTarget sim(sim_config);
        ControlLoop loop(LoopConfig{model});
        ChunkPlanner planner(loop, PlannerConfig{model});
        bool replanned = false;
        ScriptedLoop driver(loop, [&](int64_t tick, const targets::RobotState& s) {
          loop.heartbeat();
          // A gap over the chunk's switch tick makes it stale: plan it again
          // (as run_joint_move does).
          const bool stale = loop.counters().chunks_stale.load() > 0 && loop.counters().chunks_switched.load() == 0 &&
                             loop.chunks().size() == 0 && !replanned;
          if (tick == 5 || stale) {
            replanned = tick != 5;
            SubmitResult r;
            ASSERT_TRUE(planner.submit(std::span<const JointVector>(&goal, 1), tick, s.q, &r).is_ok());
          }
          if (loop.counters().chunks_switched.load() > 0) loop.request_finish();
        }, 20000);
        ASSERT_EQ(sim.run(driver), targets::TargetError::kNone)
            << targets::target_error_name(sim.last_motion().error) << " joint " << sim.last_motion().joint;
        ++runs;
        if (pacer.calls < at) break;  // the motion ended before the gap: longer gaps end sooner too
        ++gapped;
        ASSERT_EQ(loop.counters().chunks_switched.load(), 1);
        ASSERT_LT(driver.tick(), 20000) << "the loop never finished the motion";
        ASSERT_LT(max_abs_diff(driver.commands.back(), goal), 1e-12) << "finished off the goal";
        // At rest: the last commands repeat (zero velocity and acceleration).
        ASSERT_EQ(driver.commands[driver.commands.size() - 2], driver.commands.back());
        ASSERT_EQ(driver.commands[driver.commands.size() - 3], driver.commands.back());
        if (loop.counters().rejoin_replans.load() > 0) ++held_back;
      }
    }
    EXPECT_GT(gapped, 300) << runs << " runs";
    // The hard case is covered: gaps after which the guard held the
    // command back (a correction the limits did not allow) and the way
    // back was planned again.
    EXPECT_GT(held_back, 10) << gapped << " gapped runs";
    std::printf("%s: %d runs with a gap, %d of them held back by the guard\n", model.name_cstr(), gapped,
                held_back);
  }
}

TEST(ControlLoop, ASlowFirstInferenceStartsFromRestWithoutAJump) {
  targets::SimConfig sim_config;
  sim_config.initial_q = PolicyScript::reference(0.0);
  targets::SimTarget sim(sim_config);
  ControlLoop loop(LoopConfig{});
  PolicyScript policy;
  policy.first_at = 900;    // the first inference takes 0.9 s
  policy.first_delay = 900;  // from the observation at tick 0
  ScriptedLoop* driver = nullptr;
  targets::TargetError error;
  run_policy(robot::panda_arm(), policy, 3000, &driver, &loop, &sim, &error);
  std::unique_ptr<ScriptedLoop> owned(driver);
  ASSERT_EQ(error, targets::TargetError::kNone) << targets::target_error_name(error);
  EXPECT_GE(loop.counters().chunks_switched.load(), 15);
  expect_inside(robot::panda_arm(), driver->commands);
  // Nothing moved before the first chunk's switch.
  for (int k = 0; k < 900; ++k) EXPECT_EQ(driver->commands[static_cast<size_t>(k)], sim_config.initial_q);
}

TEST(ControlLoop, AChunkWhoseSwitchTickAGapJumpedOverIsTakenAfterTheGap) {
  // Missed ticks jump the loop past a chunk's switch tick: the chunk
  // continues the running trajectory there, so the loop takes it at the
  // first tick after the gap and rejoins it from the carried-on command.
  class JumpPacer final : public targets::TickPacer {
   public:
    int calls = 0;
    int wait_next_tick() noexcept override { return ++calls == 1000 ? 15 : 1; }
  } pacer;
  targets::SimConfig sim_config;
  sim_config.pacer = &pacer;
  targets::SimTarget sim(sim_config);
  ControlLoop loop(LoopConfig{});
  PlannerConfig planner_config;
  planner_config.lead_ticks = 10;
  ChunkPlanner planner(loop, planner_config);
  const JointVector a = offset(robot::kReadyPose, 0.6, 0.2), b = offset(robot::kReadyPose, -0.2, 0.3, 0.3);
  ScriptedLoop driver(loop, [&](int64_t tick, const targets::RobotState& s) {
    loop.heartbeat();
    SubmitResult r;
    if (tick == 5) {
      ASSERT_TRUE(planner.submit(std::span<const JointVector>(&a, 1), tick, s.q, &r).is_ok());
    }
    if (tick == 995) {  // its switch tick 1005 is jumped over (ticks 1000 -> 1014)
      ASSERT_TRUE(planner.submit(std::span<const JointVector>(&b, 1), tick, s.q, &r).is_ok());
      EXPECT_TRUE(r.blended);
    }
  }, 6000);
  ASSERT_EQ(sim.run(driver), targets::TargetError::kNone) << targets::target_error_name(sim.last_motion().error);
  EXPECT_EQ(loop.counters().chunks_stale.load(), 0);
  EXPECT_EQ(loop.counters().chunks_switched.load(), 2);
  EXPECT_EQ(loop.counters().missed_ticks.load(), 14);
  EXPECT_GE(loop.counters().rejoins.load(), 1);
  EXPECT_LT(max_abs_diff(driver.commands.back(), b), 1e-12);
}

// A chunk the loop sees only after its switch tick has run (the planning
// thread was late) is stale: dropped, nothing moves; a chunk planned again
// from the newer state runs.
TEST(ControlLoop, AChunkThatArrivesAfterItsTickIsStaleAndDropped) {
  targets::SimTarget sim(targets::SimConfig{});
  ControlLoop loop(LoopConfig{});
  PlannerConfig late_config;
  late_config.lead_ticks = 0;  // switch at the tick the planner read: already run when the loop looks
  ChunkPlanner late(loop, late_config);
  ChunkPlanner planner(loop, PlannerConfig{});
  const JointVector a = offset(robot::kReadyPose, 0.3, 0.2);
  ScriptedLoop driver(loop, [&](int64_t tick, const targets::RobotState& s) {
    loop.heartbeat();
    SubmitResult r;
    if (tick == 5 || tick == 50) {
      ASSERT_TRUE(late.submit(std::span<const JointVector>(&a, 1), tick, s.q, &r).is_ok());
    }
    if (tick == 100) {
      ASSERT_TRUE(planner.submit(std::span<const JointVector>(&a, 1), tick, s.q, &r).is_ok());
    }
    if (tick == 99) {
      EXPECT_EQ(loop.status().mode, ControlMode::kHold);
      EXPECT_LT(max_abs_diff(s.q, robot::kReadyPose), 1e-15);  // nothing moved
    }
  }, 4000);
  ASSERT_EQ(sim.run(driver), targets::TargetError::kNone) << targets::target_error_name(sim.last_motion().error);
  EXPECT_EQ(loop.counters().chunks_stale.load(), 2);
  EXPECT_EQ(loop.counters().chunks_switched.load(), 1);
  EXPECT_LT(max_abs_diff(driver.commands.back(), a), 1e-12);
}

// The arm moves towards `far`; a chunk predicted from an observation 0.4 s
// old (tick 100, handed over at 500) lists points along the same line, the
// first ones behind the arm by now, then turns by `turn` on joint 4.
SubmitResult stale_chunk_run(double turn, ScriptedLoop** out, ControlLoop* loop, targets::SimTarget* sim,
                             targets::TargetError* error) {
  auto planner = std::make_shared<ChunkPlanner>(*loop, PlannerConfig{});
  const JointVector start = robot::kReadyPose, far = offset(robot::kReadyPose, 1.5, 0.5);
  auto stale = std::make_shared<SubmitResult>();
  auto self = std::make_shared<ScriptedLoop*>(nullptr);
  auto* driver = new ScriptedLoop(*loop, [=](int64_t tick, const targets::RobotState& s) {
    loop->heartbeat();
    SubmitResult r;
    if (tick == 5) {
      ASSERT_TRUE(planner->submit(std::span<const JointVector>(&far, 1), tick, s.q, &r).is_ok());
    }
    if (tick == 500) {
      const JointVector observed = (*self)->states[100].q;
      std::vector<JointVector> waypoints;
      for (int i = 1; i <= 9; ++i) {
        JointVector q;
        for (int j = 0; j < kArmDof; ++j) q[j] = start[j] + (far[j] - start[j]) * 0.1 * i;
        waypoints.push_back(q);
      }
      waypoints.push_back(offset(waypoints.back(), 0.15, 0.05, turn));
      ASSERT_TRUE(planner->submit(waypoints, 100, observed, stale.get()).is_ok());
    }
  }, 4000);
  *self = driver;
  *error = sim->run(*driver);
  *out = driver;
  return *stale;
}

TEST(ControlLoop, AStaleChunkOnAMovingArmDropsWhatWasPassed) {
  targets::SimTarget sim(targets::SimConfig{});
  ControlLoop loop(LoopConfig{});
  ScriptedLoop* driver = nullptr;
  targets::TargetError error;
  const SubmitResult stale = stale_chunk_run(0.02, &driver, &loop, &sim, &error);
  std::unique_ptr<ScriptedLoop> owned(driver);
  ASSERT_EQ(error, targets::TargetError::kNone) << targets::target_error_name(sim.last_motion().error);
  EXPECT_GE(stale.dropped_waypoints, 3);
  EXPECT_TRUE(stale.blended);
  EXPECT_EQ(loop.counters().chunks_switched.load(), 2);
  expect_inside(robot::panda_arm(), driver->commands);
}

TEST(ControlLoop, AChunkTheMotionCannotBlendIntoStartsAfterAStop) {
  targets::SimTarget sim(targets::SimConfig{});
  ControlLoop loop(LoopConfig{});
  ScriptedLoop* driver = nullptr;
  targets::TargetError error;
  const SubmitResult stale = stale_chunk_run(0.6, &driver, &loop, &sim, &error);
  std::unique_ptr<ScriptedLoop> owned(driver);
  ASSERT_EQ(error, targets::TargetError::kNone) << targets::target_error_name(sim.last_motion().error);
  EXPECT_FALSE(stale.blended);
  EXPECT_TRUE(stale.stop_first);
  EXPECT_EQ(loop.counters().chunks_switched.load(), 2);
  EXPECT_EQ(loop.counters().chunks_mismatched.load(), 0);
  expect_inside(robot::panda_arm(), driver->commands);
  // At rest at the switch, then on to the chunk's end.
  const size_t k = static_cast<size_t>(stale.switch_tick);
  EXPECT_LT(max_abs_diff(driver->commands[k], driver->commands[k - 1]), 1e-12);
  const JointVector end = offset(offset(robot::kReadyPose, 1.35, 0.45), 0.15, 0.05, 0.6);
  EXPECT_LT(max_abs_diff(driver->commands.back(), end), 1e-12);
}

TEST(ControlLoop, ChunksWhoseSwitchTicksGapsJumpOverAreAllTaken) {
  // Five chunks in a row have their switch tick jumped over by missed
  // ticks: each is taken after its gap, blended into the one before, and
  // the sixth (no gap) too; nothing goes stale.
  class JumpOnRequest final : public targets::TickPacer {
   public:
    bool jump = false;
    int wait_next_tick() noexcept override {
      const bool j = jump;
      jump = false;
      return j ? 15 : 1;
    }
  } pacer;
  targets::SimConfig sim_config;
  sim_config.pacer = &pacer;
  targets::SimTarget sim(sim_config);
  ControlLoop loop(LoopConfig{});
  PlannerConfig planner_config;
  planner_config.lead_ticks = 10;
  ChunkPlanner planner(loop, planner_config);
  const JointVector far = offset(robot::kReadyPose, 1.5, 0.4, 0.5);
  int submitted = 0;
  SubmitResult last;
  ScriptedLoop driver(loop, [&](int64_t tick, const targets::RobotState& s) {
    loop.heartbeat();
    if (tick == 5) {
      ASSERT_TRUE(planner.submit(std::span<const JointVector>(&far, 1), tick, s.q, &last).is_ok());
    }
    if (tick >= 200 && loop.chunks().size() == 0 && submitted < 6 && tick % 20 == 0) {
      const JointVector goal = offset(robot::kReadyPose, 1.5, 0.4, 0.5 + 0.01 * (submitted + 1));
      const Status st = planner.submit(std::span<const JointVector>(&goal, 1), tick, s.q, &last);
      ASSERT_TRUE(st.is_ok()) << st.message();
      if (++submitted < 6) pacer.jump = true;
    }
  }, 5000);
  ASSERT_EQ(sim.run(driver), targets::TargetError::kNone) << targets::target_error_name(sim.last_motion().error);
  EXPECT_EQ(submitted, 6);
  EXPECT_EQ(loop.counters().chunks_stale.load(), 0);
  EXPECT_EQ(loop.counters().chunks_switched.load(), 7);
  EXPECT_EQ(loop.counters().missed_ticks.load(), 5 * 14);
  EXPECT_TRUE(last.blended);
  const JointVector last_goal = offset(robot::kReadyPose, 1.5, 0.4, 0.5 + 0.06);
  EXPECT_LT(max_abs_diff(driver.commands.back(), last_goal), 1e-12);
}

TEST(ControlLoop, WatchdogBrakesInsideTheLimitsWhenHeartbeatsStop) {
  for (const robot::ArmModel& model : {robot::panda_arm(), robot::fr3_arm()}) {
    SCOPED_TRACE(model.name_cstr());
    targets::SimConfig sim_config;
    sim_config.model = model;
    targets::SimTarget sim(sim_config);
    LoopConfig config{model};
    config.heartbeat_timeout_ticks = 100;
    ControlLoop loop(config);
    ChunkPlanner planner(loop, PlannerConfig{model});
    const JointVector goal = offset(robot::kReadyPose, 1.2, -0.4, 0.6, 0.4);
    ScriptedLoop driver(loop, [&](int64_t tick, const targets::RobotState& s) {
      if (tick < 400) loop.heartbeat();  // inference stops at 0.4 s
      if (tick == 5) {
        SubmitResult r;
        ASSERT_TRUE(planner.submit(std::span<const JointVector>(&goal, 1), tick, s.q, &r).is_ok());
      }
    }, 3000);
    ASSERT_EQ(sim.run(driver), targets::TargetError::kNone) << targets::target_error_name(sim.last_motion().error);
    EXPECT_EQ(loop.counters().brakes.load(), 1);
    expect_inside(model, driver.commands);
    // Stopped short of the goal, at rest, holding.
    EXPECT_GT(max_abs_diff(driver.commands.back(), goal), 0.01);
    EXPECT_EQ(driver.commands[driver.commands.size() - 2], driver.commands.back());
    EXPECT_EQ(loop.status().mode, ControlMode::kHold);
  }
}

TEST(ControlLoop, RequestedBrakeAndRestartFromRest) {
  targets::SimTarget sim(targets::SimConfig{});
  ControlLoop loop(LoopConfig{});
  ChunkPlanner planner(loop, PlannerConfig{});
  const JointVector goal = offset(robot::kReadyPose, 1.0, 0.3), back = robot::kReadyPose;
  std::string braking_error;
  ScriptedLoop driver(loop, [&](int64_t tick, const targets::RobotState& s) {
    loop.heartbeat();
    SubmitResult r;
    if (tick == 5) {
      ASSERT_TRUE(planner.submit(std::span<const JointVector>(&goal, 1), tick, s.q, &r).is_ok());
    }
    if (tick == 300) loop.request_brake();  // e.g. the next chunk was rejected by the collision check
    if (tick == 302) braking_error = planner.submit(std::span<const JointVector>(&back, 1), tick, s.q, &r).message();
    if (tick == 2000) {
      ASSERT_TRUE(planner.submit(std::span<const JointVector>(&back, 1), tick, s.q, &r).is_ok());
    }
  }, 5000);
  ASSERT_EQ(sim.run(driver), targets::TargetError::kNone);
  EXPECT_NE(braking_error.find("braking"), std::string::npos) << braking_error;
  EXPECT_EQ(loop.counters().brakes.load(), 1);
  EXPECT_EQ(loop.counters().chunks_switched.load(), 2);
  expect_inside(robot::panda_arm(), driver.commands);
  EXPECT_LT(max_abs_diff(driver.commands.back(), back), 1e-12);
}

TEST(ControlLoop, ErrorReportWrittenAfterTheStop) {
  // The loop believes it drives a Panda; the robot is an FR3 (lower
  // acceleration limit): the simulator stops the motion with an error.
  targets::SimConfig sim_config;
  sim_config.model = robot::fr3_arm();
  targets::SimTarget sim(sim_config);
  ControlLoop loop(LoopConfig{robot::panda_arm()});
  ChunkPlanner planner(loop, PlannerConfig{robot::panda_arm()});
  const JointVector goal = offset(robot::kReadyPose, 1.2);
  ScriptedLoop driver(loop, [&](int64_t tick, const targets::RobotState& s) {
    loop.heartbeat();
    SubmitResult r;
    if (tick == 5) {
      ASSERT_TRUE(planner.submit(std::span<const JointVector>(&goal, 1), tick, s.q, &r).is_ok());
    }
  }, 3000);
  const targets::TargetError error = sim.run(driver);
  ASSERT_NE(error, targets::TargetError::kNone);
  const std::string path = (std::filesystem::temp_directory_path() / "i2a_control_error_report.csv").string();
  ASSERT_TRUE(loop.log().write_csv(path, targets::target_error_name(error)).is_ok());
  std::ifstream in(path);
  std::string first;
  std::getline(in, first);
  EXPECT_EQ(first, std::string("# ") + targets::target_error_name(error));
  int lines = 0;
  for (std::string line; std::getline(in, line);) ++lines;
  EXPECT_EQ(lines, 2 + std::min<int>(static_cast<int>(driver.commands.size()), TickLog::kCapacity));  // comment, columns, ticks
  std::filesystem::remove(path);
  EXPECT_EQ(loop.log().at(loop.log().size() - 1).tick, driver.tick());
}

TEST(ControlLoop, GripperActionsFireWhereThePathPassesTheirWaypoint) {
  targets::SimTarget sim(targets::SimConfig{});
  ControlLoop loop(LoopConfig{});
  ChunkPlanner planner(loop, PlannerConfig{});
  const std::vector<JointVector> waypoints = {offset(robot::kReadyPose, 0.2), offset(robot::kReadyPose, 0.4)};
  const std::vector<std::pair<int, targets::GripperCommand>> gripper = {
      {1, targets::GripperCommand{targets::GripperCommand::Kind::kGrasp, 0.02}}};
  int64_t fired_at = -1;
  ScriptedLoop driver(loop, [&](int64_t tick, const targets::RobotState& s) {
    loop.heartbeat();
    SubmitResult r;
    if (tick == 5) {
      ASSERT_TRUE(planner.submit(waypoints, tick, s.q, &r, gripper).is_ok());
    }
    if (fired_at < 0 && loop.gripper_commands().front() != nullptr) {
      fired_at = tick;
      EXPECT_EQ(sim.gripper(*loop.gripper_commands().front()), targets::TargetError::kNone);
      loop.gripper_commands().pop();
    }
  }, 3000);
  ASSERT_EQ(sim.run(driver), targets::TargetError::kNone);
  ASSERT_GT(fired_at, 0);
  EXPECT_TRUE(sim.gripper_holding());
  // It fired when the arm reached the second waypoint (the end here).
  EXPECT_LT(max_abs_diff(driver.states[static_cast<size_t>(fired_at)].q, waypoints[1]), 1e-9);
}

TEST(ChunkPlanner, RejectsBadPredictionsWithANamedError) {
  ControlLoop loop(LoopConfig{});
  ChunkPlanner planner(loop, PlannerConfig{});
  SubmitResult r;
  const JointVector q = robot::kReadyPose;
  EXPECT_NE(planner.submit({}, 0, q, &r).message().find("no waypoint"), std::string::npos);
  EXPECT_NE(planner.submit(std::span<const JointVector>(&q, 1), 0, q, &r).message().find("not started"), std::string::npos);
  // Started: a NaN waypoint is named.
  targets::SimTarget sim(targets::SimConfig{});
  std::string nan_error, gripper_error, range_error;
  ScriptedLoop driver(loop, [&](int64_t tick, const targets::RobotState& s) {
    if (tick != 3) return;
    std::vector<JointVector> bad = {offset(q, 0.1), offset(q, 0.2)};
    bad[1][2] = NAN;
    nan_error = planner.submit(bad, tick, s.q, &r).message();
    const std::vector<std::pair<int, targets::GripperCommand>> g = {{5, targets::GripperCommand{}}};
    gripper_error = planner.submit(bad, tick, s.q, &r, g).message();
    JointVector out_of_range = q;
    out_of_range[3] = robot::joint_limits(RobotModel::kPanda).upper[3] + 0.05;
    range_error = planner.submit(std::span<const JointVector>(&out_of_range, 1), tick, s.q, &r).message();
  }, 10);
  ASSERT_EQ(sim.run(driver), targets::TargetError::kNone);
  EXPECT_NE(nan_error.find("waypoint 1 has a non-finite"), std::string::npos) << nan_error;
  EXPECT_NE(gripper_error.find("gripper action at waypoint 5"), std::string::npos) << gripper_error;
  EXPECT_NE(range_error.find("joint 4 would leave its range"), std::string::npos) << range_error;
}

TEST(ChunkPlanner, DropsTheWaypointsTheArmHasPassed) {
  const JointVector observed{};
  std::vector<JointVector> waypoints;
  for (int i = 1; i <= 5; ++i) waypoints.push_back(JointVector{0.1 * i});
  EXPECT_EQ(first_unpassed_waypoint(observed, waypoints, JointVector{0.0}), 0);
  EXPECT_EQ(first_unpassed_waypoint(observed, waypoints, JointVector{0.05}), 0);
  EXPECT_EQ(first_unpassed_waypoint(observed, waypoints, JointVector{0.25}), 2);
  EXPECT_EQ(first_unpassed_waypoint(observed, waypoints, JointVector{0.6}), 5);
}

}  // namespace
}  // namespace i2a::control
