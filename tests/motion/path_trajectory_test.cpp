// PathTrajectory and blend_start: random seeded paths on both models, timed
// and sampled at 1 kHz exactly as the loop commands them, stay inside the
// Franka limits by the controller's own finite differences; the motion
// starts at the start and ends at the last waypoint at rest; a switch to a
// new path from a moving state (blend) has no velocity or acceleration
// step; the watchdog's brake stays inside the limits and on the path.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "common/splitmix64.h"
#include "motion/blend_start.h"
#include "motion/joint_limits.h"
#include "motion/path_trajectory.h"
#include "robot/franka_model.h"
#include "tests/motion/tick_check.h"

namespace i2a::motion {
namespace {

using robot::JointVector;
using robot::kArmDof;
using robot::RobotModel;

// A random walk kept 0.3 rad inside both models' position limits.
std::vector<JointVector> random_waypoints(SplitMix64& rng, JointVector q, int count, double step) {
  const auto& panda = robot::joint_limits(RobotModel::kPanda);
  const auto& fr3 = robot::joint_limits(RobotModel::kFr3);
  std::vector<JointVector> out;
  for (int i = 0; i < count; ++i) {
    for (int j = 0; j < kArmDof; ++j) {
      const double lo = std::max(panda.lower[j], fr3.lower[j]) + 0.3;
      const double hi = std::min(panda.upper[j], fr3.upper[j]) - 0.3;
      q[j] = std::clamp(q[j] + step * (2 * rng.uniform() - 1), lo, hi);
    }
    out.push_back(q);
  }
  return out;
}

JointVector home() { return robot::kReadyPose; }

// Samples the trajectory at ticks 0..end (plus a few held ticks after it).
std::vector<JointVector> ticks_of(const PathTrajectory& trajectory, int first_tick = 0, int last_tick = -1) {
  std::vector<JointVector> out;
  const int end = last_tick >= 0 ? last_tick : static_cast<int>(std::ceil(trajectory.duration() / kTickSeconds)) + 3;
  for (int k = first_tick; k <= end; ++k) out.push_back(trajectory.at(k * kTickSeconds).q);
  return out;
}

PathTrajectory plan_from_rest(const robot::ArmModel& model, const JointVector& q0, const std::vector<JointVector>& waypoints,
                              int max_windows = 1) {
  TrajectorySample rest;
  rest.q = q0;
  TimedStart start;
  EXPECT_TRUE(blend_start(rest, waypoints.front(), &start).is_ok());
  JointPath path;
  EXPECT_TRUE(path.build(start.path, waypoints).is_ok());
  PathTrajectory trajectory;
  const Status status = trajectory.plan(path, model, start.v0, start.a0, PathTrajectory::kDefaultLimitScale, max_windows);
  EXPECT_TRUE(status.is_ok()) << status.message();
  return trajectory;
}

TEST(PathTrajectory, RandomPathsStayInsideTheLimitsOfBothModels) {
  for (const robot::ArmModel& model : {robot::panda_arm(), robot::fr3_arm()}) {
    for (uint64_t seed = 1; seed <= 12; ++seed) {
      SCOPED_TRACE(std::string(model.name_cstr()) + " seed " + std::to_string(seed));
      SplitMix64 rng(seed);
      const auto waypoints = random_waypoints(rng, home(), 1 + static_cast<int>(seed % 8), 0.25);
      const PathTrajectory trajectory = plan_from_rest(model, home(), waypoints);
      const auto ticks = ticks_of(trajectory);
      const auto check = testing::check_ticks(model, ticks);
      EXPECT_TRUE(check.inside()) << check.describe();
      // Not needlessly slow either: some limit is approached.
      EXPECT_GT(std::max({check.velocity, check.acceleration, check.jerk}), 0.1) << check.describe();
      for (int j = 0; j < kArmDof; ++j) {
        EXPECT_EQ(ticks.front()[j], home()[j]);
        EXPECT_NEAR(ticks.back()[j], waypoints.back()[j], 1e-12);
      }
      EXPECT_TRUE(trajectory.at(trajectory.duration()).finished);
      // Every waypoint is passed through.
      for (int i = 0; i < trajectory.path().waypoint_count(); ++i) {
        const JointVector q = trajectory.path().position(trajectory.path().waypoint_s(i));
        for (int j = 0; j < kArmDof; ++j) EXPECT_NEAR(q[j], waypoints[i][j], 1e-12);
      }
    }
  }
}

TEST(PathTrajectory, SampleDerivativesMatchFiniteDifferences) {
  SplitMix64 rng(5);
  const PathTrajectory trajectory = plan_from_rest(robot::panda_arm(), home(), random_waypoints(rng, home(), 5, 0.3));
  const double h = 1e-6;
  for (int k = 1; k < 100; ++k) {
    const double t = trajectory.duration() * k / 100.0;
    const TrajectorySample x = trajectory.at(t), xp = trajectory.at(t + h), xm = trajectory.at(t - h);
    for (int j = 0; j < kArmDof; ++j) {
      EXPECT_NEAR((xp.q[j] - xm.q[j]) / (2 * h), x.dq[j], 1e-6);
      EXPECT_NEAR((xp.dq[j] - xm.dq[j]) / (2 * h), x.ddq[j], 1e-3);
    }
  }
}

TEST(PathTrajectory, BlendFromAMovingStateHasNoStep) {
  int switched = 0, refused_related = 0, single_switched = 0, windowed = 0;
  for (const robot::ArmModel& model : {robot::panda_arm(), robot::fr3_arm()}) {
    for (uint64_t seed = 20; seed < 40; ++seed) {
      SCOPED_TRACE(std::string(model.name_cstr()) + " seed " + std::to_string(seed));
      SplitMix64 rng(seed);
      const auto first_points = random_waypoints(rng, home(), 6, 0.3);
      // The running motion timed with one limit (as the scenario was made
      // for); the arm is then as fast at the switch for both plans below.
      const PathTrajectory first = plan_from_rest(model, home(), first_points);
      const int first_ticks = static_cast<int>(first.duration() / kTickSeconds);
      const int switch_tick = 1 + static_cast<int>(rng.below(static_cast<size_t>(first_ticks - 1)));
      const TrajectorySample at_switch = first.at(switch_tick * kTickSeconds);
      // The next chunk: a policy's next prediction follows the arm's way
      // ahead (with noise) for a few points, then goes on a little; every
      // fourth one is unrelated to the motion and may be refused (a fast
      // arm cannot slow to the new path's speed limit within it: the loop
      // then finishes the running chunk and starts the new one from rest).
      std::vector<JointVector> second_points;
      const bool unrelated = seed % 4 == 0;
      for (int i = 1; i <= 4 && !unrelated; ++i) {
        JointVector q = first.at((switch_tick + 150 * i) * kTickSeconds).q;
        for (double& x : q) x += 0.01 * (2 * rng.uniform() - 1);
        second_points.push_back(q);
      }
      const JointVector from = unrelated ? first.at((switch_tick + 100) * kTickSeconds).q : second_points.back();
      for (const JointVector& q : random_waypoints(rng, from, unrelated ? 3 : 2, unrelated ? 0.2 : 0.1)) {
        second_points.push_back(q);
      }
      TimedStart start;
      ASSERT_TRUE(blend_start(at_switch, second_points.front(), &start).is_ok());
      JointPath path;
      ASSERT_TRUE(path.build(start.path, second_points).is_ok());
      PathTrajectory second, single;
      const Status status =
          second.plan(path, model, start.v0, start.a0, PathTrajectory::kDefaultLimitScale, JerkLimitedProfile::kMaxWindows);
      if (single.plan(path, model, start.v0, start.a0, PathTrajectory::kDefaultLimitScale, 1).is_ok()) ++single_switched;
      if (status.is_ok() && second.windows_used() > 1) ++windowed;
      if (!status.is_ok()) {
        // The one refusal: the arm cannot slow to the new path's (global)
        // speed limit in time. Never anything else.
        EXPECT_NE(status.message().find("too short to slow"), std::string::npos) << status.message();
        refused_related += unrelated ? 0 : 1;
        continue;  // the new path turns too sharply for the speed: the loop keeps the old one
      }
      ++switched;
      const TrajectorySample s0 = second.at(0.0);
      for (int j = 0; j < kArmDof; ++j) {
        EXPECT_NEAR(s0.q[j], at_switch.q[j], 1e-12);
        EXPECT_NEAR(s0.dq[j], at_switch.dq[j], 1e-9);
        EXPECT_NEAR(s0.ddq[j], at_switch.ddq[j], 1e-6);
      }
      auto ticks = ticks_of(first, 0, switch_tick);
      const auto rest = ticks_of(second, 1);
      ticks.insert(ticks.end(), rest.begin(), rest.end());
      const auto check = testing::check_ticks(model, ticks);
      EXPECT_TRUE(check.inside()) << "switch at tick " << switch_tick << ": " << check.describe();
    }
  }
  EXPECT_GE(switched, 30);
  EXPECT_LE(refused_related, 3);  // of 30 chunks that continue the motion
  // Per-window limits blend at least every chunk one limit did.
  std::printf("blends: %d of 40 with per-window limits (%d timed per window), %d with one limit\n", switched, windowed,
              single_switched);
  EXPECT_GE(switched, single_switched);
}

TEST(PathTrajectory, BrakeFromAnyTickStaysInsideTheLimitsAndOnThePath) {
  for (const robot::ArmModel& model : {robot::panda_arm(), robot::fr3_arm()}) {
    for (uint64_t seed = 50; seed < 60; ++seed) {
      SCOPED_TRACE(std::string(model.name_cstr()) + " seed " + std::to_string(seed));
      SplitMix64 rng(seed);
      const PathTrajectory planned = plan_from_rest(model, home(), random_waypoints(rng, home(), 4, 0.4));
      const int total = static_cast<int>(planned.duration() / kTickSeconds);
      const int brake_tick = static_cast<int>(rng.below(static_cast<size_t>(total)));
      PathTrajectory braking = planned;
      braking.stop_from(brake_tick * kTickSeconds);
      EXPECT_LE(braking.duration(), planned.duration() + 1e-9);
      auto ticks = ticks_of(planned, 0, brake_tick);
      const auto rest = ticks_of(braking, brake_tick + 1);
      ticks.insert(ticks.end(), rest.begin(), rest.end());
      const auto check = testing::check_ticks(model, ticks);
      EXPECT_TRUE(check.inside()) << "brake at tick " << brake_tick << ": " << check.describe();
      const TrajectorySample end = braking.at(braking.duration() + 0.01);
      EXPECT_TRUE(end.finished);
      for (int j = 0; j < kArmDof; ++j) EXPECT_EQ(end.dq[j], 0.0);
      EXPECT_LE(end.s, planned.path().length());
    }
  }
}

TEST(PathTrajectory, Fr3SlowsNearAPositionLimitAndRefusesToMoveAtIt) {
  // FR3 joint 4's upper velocity bound falls to zero at q4 = -0.1458.
  JointVector q0 = home();
  JointVector near = q0;
  near[3] = -0.25;
  const PathTrajectory trajectory = plan_from_rest(robot::fr3_arm(), q0, {near});
  const auto check = testing::check_ticks(robot::fr3_arm(), ticks_of(trajectory));
  EXPECT_TRUE(check.inside()) << check.describe();
  const PathTrajectory panda = plan_from_rest(robot::panda_arm(), q0, {near});
  EXPECT_GT(trajectory.duration(), panda.duration());

  JointVector at_stop = q0;
  at_stop[3] = -0.1458 + 0.0005;
  JointPath path;
  PathStart start;
  start.q = q0;
  ASSERT_TRUE(path.build(start, std::span<const JointVector>(&at_stop, 1)).is_ok());
  PathTrajectory refused;
  const Status status = refused.plan(path, robot::fr3_arm());
  EXPECT_NE(status.message().find("joint 4"), std::string::npos) << status.message();
}

TEST(PathTrajectory, RejectsAnEmptyPathAndBadStarts) {
  PathTrajectory trajectory;
  EXPECT_NE(trajectory.plan(JointPath(), robot::panda_arm()).message().find("empty"), std::string::npos);
  JointPath path;
  const JointVector goal = {0.1, 0, 0, -1, 0, 1, 0};
  ASSERT_TRUE(path.build(PathStart{}, std::span<const JointVector>(&goal, 1)).is_ok());
  EXPECT_FALSE(trajectory.plan(path, robot::panda_arm(), -1.0).is_ok());
  EXPECT_FALSE(trajectory.plan(path, robot::panda_arm(), 0.0, NAN).is_ok());
  EXPECT_FALSE(trajectory.plan(path, robot::panda_arm(), 0.0, 0.0, 1.5).is_ok());
  // Far too fast for the path to stop in.
  EXPECT_FALSE(trajectory.plan(path, robot::panda_arm(), 50.0).is_ok());
}

// Per-window speed limits: a path that runs straight along joint 1 and
// turns sharply once is slowed only around the turn; with one limit for the
// whole path (the former plan) it is slow everywhere. Both inside the
// limits by the controller's finite differences.
TEST(PathTrajectory, OneSharpTurnSlowsOnlyTheStretchAroundIt) {
  for (const robot::ArmModel& model : {robot::panda_arm(), robot::fr3_arm()}) {
    SCOPED_TRACE(model.name_cstr());
    std::vector<JointVector> waypoints;
    JointVector q = home();
    for (int i = 0; i < 4; ++i) {
      q[0] += 0.25;
      waypoints.push_back(q);
    }
    q[1] += 0.06;  // the turn: a short step sideways
    waypoints.push_back(q);
    for (int i = 0; i < 4; ++i) {
      q[0] -= 0.25;
      waypoints.push_back(q);
    }
    TrajectorySample rest;
    rest.q = home();
    TimedStart start;
    ASSERT_TRUE(blend_start(rest, waypoints.front(), &start).is_ok());
    JointPath path;
    ASSERT_TRUE(path.build(start.path, waypoints).is_ok());
    PathTrajectory windowed, single;
    ASSERT_TRUE(windowed.plan(path, model, 0.0, 0.0, PathTrajectory::kDefaultLimitScale, JerkLimitedProfile::kMaxWindows).is_ok());
    ASSERT_TRUE(single.plan(path, model, 0.0, 0.0, PathTrajectory::kDefaultLimitScale, 1).is_ok());
    EXPECT_GT(windowed.profile().window_count(), 1);
    EXPECT_EQ(single.profile().window_count(), 1);
    for (const PathTrajectory* t : {&windowed, &single}) {
      const auto check = testing::check_ticks(model, ticks_of(*t));
      EXPECT_TRUE(check.inside()) << check.describe();
      EXPECT_NEAR(t->at(t->duration()).q[0], waypoints.back()[0], 1e-12);
    }
    std::printf("%s: one sharp turn, 9 waypoints: %.3f s with per-window limits, %.3f s with one limit (ratio %.2f)\n",
                model.name_cstr(), windowed.duration(), single.duration(),
                windowed.duration() / single.duration());
    EXPECT_LT(windowed.duration(), 0.6 * single.duration());
    // Fast on the straight stretches: joint 1 well above the single plan's top speed.
    double top_windowed = 0.0, top_single = 0.0;
    for (int k = 0; k * kTickSeconds < single.duration(); ++k) {
      top_windowed = std::max(top_windowed, std::abs(windowed.at(k * kTickSeconds).dq[0]));
      top_single = std::max(top_single, std::abs(single.at(k * kTickSeconds).dq[0]));
    }
    EXPECT_GT(top_windowed, 1.5 * top_single);
  }
}

// The brake on a path with per-window limits: from any tick, inside the
// limits; the quickest stop is kept unless it would enter a window faster
// than it allows (then the rest of the plan, which slows in time); count both.
TEST(PathTrajectory, BrakeWithPerWindowLimitsStaysInsideTheLimits) {
  int quick = 0, kept_plan = 0;
  for (const robot::ArmModel& model : {robot::panda_arm(), robot::fr3_arm()}) {
    for (uint64_t seed = 70; seed < 82; ++seed) {
      SCOPED_TRACE(std::string(model.name_cstr()) + " seed " + std::to_string(seed));
      SplitMix64 rng(seed);
      const PathTrajectory planned =
          plan_from_rest(model, home(), random_waypoints(rng, home(), 8, 0.3), JerkLimitedProfile::kMaxWindows);
      const int total = static_cast<int>(planned.duration() / kTickSeconds);
      for (int trial = 0; trial < 8; ++trial) {
        const int brake_tick = static_cast<int>(rng.below(static_cast<size_t>(total)));
        PathTrajectory braking = planned;
        braking.stop_from(brake_tick * kTickSeconds);
        (braking.duration() < planned.duration() - 1e-9 ? quick : kept_plan) += 1;
        auto ticks = ticks_of(planned, 0, brake_tick);
        const auto rest = ticks_of(braking, brake_tick + 1);
        ticks.insert(ticks.end(), rest.begin(), rest.end());
        const auto check = testing::check_ticks(model, ticks);
        EXPECT_TRUE(check.inside()) << "brake at tick " << brake_tick << ": " << check.describe();
      }
    }
  }
  std::printf("brakes: %d quickest stops, %d kept the plan\n", quick, kept_plan);
  EXPECT_GE(quick, 150);  // of 192
}

}  // namespace
}  // namespace i2a::motion
