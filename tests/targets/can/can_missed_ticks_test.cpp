// Missed ticks on a CAN arm. MIT-mode motors hold their last command over a
// period without one (CanRobotTarget::gap_behaviour() is kHolds); the
// Franka's controller carries it on. With a holding robot the loop pauses
// its clock over a gap, so the motion resumes where it stopped. A loop whose
// path runs on while the arm stands still restarts its rejoin after every
// gap, and on a host that misses most periods (the test VM under TCG) the
// command crawls and never reaches the keypose (docs/can.md). Here a seeded
// pacer misses 1-5 periods on most ticks, as the VM does, over the
// socketpair bus.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "common/splitmix64.h"
#include "control/chunk_planner.h"
#include "control/control_loop.h"
#include "targets/can/can_robot_target.h"
#include "tests/motion/tick_check.h"
#include "tests/targets/can/keypose_driver.h"
#include "tests/targets/can/sim_bus.h"

namespace i2a::can {
namespace {

using robot::JointVector;

// Misses 1-5 periods before `gappy_share` of the ticks (seeded).
class GappyPacer final : public targets::TickPacer {
 public:
  GappyPacer(uint64_t seed, double gappy_share) : rng_(seed), share_(gappy_share) {}
  int wait_next_tick() noexcept override {
    const int elapsed = rng_.uniform() < share_ ? 2 + static_cast<int>(rng_.below(5)) : 1;
    periods += elapsed;
    return elapsed;
  }
  int64_t periods = 0;

 private:
  SplitMix64 rng_;
  double share_;
};

using testing::KeyposeDriver;
using testing::keypose_goal_from;

struct KeyposeRun {
  targets::TargetError error = targets::TargetError::kNone;
  int64_t reached_call = -1, calls = 0, periods = 0, rejoins = 0, limited = 0, missed = 0;
  double closest = 1e9;  // the command's closest approach to the goal, max over joints, rad
  motion::testing::TickCheck check;  // the commands per call, as the loop's clock sees them
  std::vector<JointVector> commands;
};

// One keypose on OpenArm; `gappy_share` of the ticks come after a gap;
// the loop told how the robot bridges them (`gaps`).
KeyposeRun run_keypose(double gappy_share, targets::GapBehaviour gaps, uint64_t seed) {
  const ArmConfig c = testing::openarm_config();
  testing::SimBus bus(c);
  GappyPacer pacer(seed, gappy_share);
  // Gaps are the point here, not a fault: no stop after 20 missed ticks.
  auto target = testing::make_target(bus, c, &pacer, 1000000);
  KeyposeRun out;
  if (target == nullptr) return out;
  EXPECT_EQ(target->gap_behaviour(), targets::GapBehaviour::kHolds);
  targets::RobotState s;
  EXPECT_EQ(target->read_once(&s), targets::TargetError::kNone);
  control::LoopConfig loop_config = control::loop_config_for(*target);
  loop_config.gaps = gaps;
  control::ControlLoop loop(loop_config);
  control::ChunkPlanner planner(loop, control::PlannerConfig{loop_config.model});
  const JointVector goal = keypose_goal_from(s.q);
  KeyposeDriver driver(loop, planner, goal, {6000, 50, false});
  out.error = target->run(driver);
  EXPECT_TRUE(driver.submit_status.is_ok()) << driver.submit_status.message();
  out.reached_call = driver.reached_call;
  out.calls = static_cast<int64_t>(driver.commands.size());
  out.periods = pacer.periods;
  out.rejoins = loop.counters().rejoins.load();
  out.limited = loop.counters().limit_interventions.load();
  out.missed = loop.counters().missed_ticks.load();
  for (const JointVector& q : driver.commands) {
    double off = 0.0;
    for (int j = 0; j < robot::kArmDof; ++j) off = std::max(off, std::fabs(q[j] - goal[j]));
    out.closest = std::min(out.closest, off);
  }
  out.check = motion::testing::check_ticks(loop_config.model, driver.commands);
  out.commands = driver.commands;
  return out;
}

// The loop's clock pauses with the robot: whatever share of the ticks
// comes after a gap, the command stream is the one of a run without gaps,
// call for call (no rejoin, no limit touched), and the keypose is reached
// after the same number of calls.
TEST(CanMissedTicks, AHoldingArmReachesItsKeyposeHoweverManyPeriodsAreMissed) {
  const KeyposeRun clean = run_keypose(0.0, targets::GapBehaviour::kHolds, 1);
  ASSERT_EQ(clean.error, targets::TargetError::kNone);
  ASSERT_GT(clean.reached_call, 0) << "no gaps: the keypose must be reached";
  for (const double share : {0.1, 0.5, 0.9}) {
    SCOPED_TRACE("share of ticks after a gap " + std::to_string(share));
    const KeyposeRun r = run_keypose(share, targets::GapBehaviour::kHolds, 7);
    std::printf("gappy share %.1f: %lld periods missed in %lld calls (%lld periods); keypose after %lld calls "
                "(%lld without gaps); rejoins %lld, limited %lld\n",
                share, static_cast<long long>(r.missed), static_cast<long long>(r.calls),
                static_cast<long long>(r.periods), static_cast<long long>(r.reached_call),
                static_cast<long long>(clean.reached_call), static_cast<long long>(r.rejoins),
                static_cast<long long>(r.limited));
    ASSERT_EQ(r.error, targets::TargetError::kNone) << targets::target_error_name(r.error);
    EXPECT_GT(r.missed, 0);
    EXPECT_EQ(r.reached_call, clean.reached_call);
    EXPECT_TRUE(r.commands == clean.commands) << "the command stream differs from the run without gaps";
    EXPECT_EQ(r.rejoins, 0);
    EXPECT_EQ(r.limited, 0);
    EXPECT_TRUE(r.check.inside()) << r.check.describe();
  }
}

// The same robot with the loop told the Franka's rule (the robot carries
// the command on): the path runs on over every gap while the arm stands
// still, every gap restarts the rejoin, and with most ticks after a gap
// the command never reaches the keypose. This is the defect the holding
// clock removes; the test shows the scenario above is the one that needs it.
TEST(CanMissedTicks, TheCarryOnClockOnAHoldingArmCrawls) {
  const KeyposeRun r = run_keypose(0.9, targets::GapBehaviour::kCarriesOn, 7);
  std::printf("carry-on clock, gappy share 0.9: %lld calls, rejoins %lld, closest approach %.4f rad\n",
              static_cast<long long>(r.calls), static_cast<long long>(r.rejoins), r.closest);
  ASSERT_EQ(r.error, targets::TargetError::kNone) << targets::target_error_name(r.error);
  EXPECT_LT(r.reached_call, 0);
  EXPECT_GT(r.rejoins, 1000);
  EXPECT_GT(r.closest, 0.01);
}

}  // namespace
}  // namespace i2a::can
