// run_joint_move (control/joint_move.h), as `i2a move` drives it, on the
// simulated Franka paced in real time: the arm reaches the goal inside the
// limits; a goal outside the range or not finite is refused before
// anything moves; the collision check refuses a path through a box (nothing
// moves); a stall the robot stops on (25 missed ticks) is reported with its
// error name and the last ticks, the stall among them.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <memory>
#include <vector>

#include "control/joint_move.h"
#include "control/monotonic_pacer.h"
#include "control/safety_path_verifier.h"
#include "robot/franka_model.h"
#include "safety/chunk_check.h"
#include "safety/scene.h"
#include "targets/sim/sim_target.h"
#include "tests/motion/tick_check.h"
#include "tests/safety/safety_test_util.h"

namespace i2a::control {
namespace {

using robot::JointVector;

JointVector near_ready(double d0, double d1 = 0.0) {
  JointVector q = robot::kReadyPose;
  q[0] += d0;
  q[1] += d1;
  return q;
}

std::vector<JointVector> commanded(const JointMoveReport& r) {
  std::vector<JointVector> out;
  for (const TickRecord& t : r.last_ticks) out.push_back(t.q_c);
  return out;
}

TEST(JointMove, ReachesTheGoalOnTheSimulatorInsideTheLimits) {
  for (const robot::ArmModel& model : {robot::panda_arm(), robot::fr3_arm()}) {
    SCOPED_TRACE(model.name_cstr());
    MonotonicPacer pacer;
    targets::SimConfig sim_config;
    sim_config.model = model;
    sim_config.pacer = &pacer;
    // Real-time pacing without real-time scheduling (rt off) on a shared
    // machine: a 20 ms stall of the host would end the run with the FCI's
    // communication_constraints_violation, which says nothing about the
    // loop (that stop has its own tests). Every gap is ridden out instead,
    // and every command is still checked by the simulator.
    sim_config.max_missed_ticks = 1000;
    targets::SimTarget sim(sim_config);
    JointMoveOptions options;
    options.goal = near_ready(0.15, -0.1);
    options.rt = RtMode::kOff;
    options.pacer = &pacer;
    const JointMoveReport r = run_joint_move(sim, options);
    ASSERT_TRUE(r.status.is_ok()) << r.status.message();
    EXPECT_EQ(r.error, targets::TargetError::kNone);
    EXPECT_EQ(r.start_q, robot::kReadyPose);
    for (int j = 0; j < robot::kArmDof; ++j) EXPECT_NEAR(r.final_q[j], options.goal[j], 1e-9);
    EXPECT_EQ(r.brakes, 0);
    EXPECT_GT(r.ticks, 100);
    ASSERT_EQ(static_cast<int64_t>(r.last_ticks.size()), std::min<int64_t>(r.ticks, TickLog::kCapacity));
    // The whole motion, by the controller's finite differences (the missed
    // ticks of a loaded machine are ridden out by the loop and allowed here
    // only as the simulator allowed them: it accepted every command).
    if (r.missed_ticks == 0 && r.ticks <= TickLog::kCapacity) {
      const auto check = motion::testing::check_ticks(model, commanded(r));
      EXPECT_TRUE(check.inside()) << check.describe();
    }
  }
}

TEST(JointMove, RefusesABadGoalBeforeMoving) {
  targets::SimTarget sim(targets::SimConfig{});
  JointMoveOptions options;
  options.rt = RtMode::kOff;
  options.goal = near_ready(0.0);
  options.goal[3] = 0.5;  // joint 4 above its upper limit
  JointMoveReport r = run_joint_move(sim, options);
  ASSERT_FALSE(r.status.is_ok());
  EXPECT_NE(r.status.message().find("joint 4"), std::string::npos) << r.status.message();
  EXPECT_EQ(r.ticks, 0);
  options.goal[3] = std::nan("");
  r = run_joint_move(sim, options);
  EXPECT_NE(r.status.message().find("not finite"), std::string::npos) << r.status.message();
}

TEST(JointMove, TheCollisionCheckRefusesAPathThroughABox) {
  MonotonicPacer pacer;
  targets::SimConfig sim_config;
  sim_config.pacer = &pacer;
  targets::SimTarget sim(sim_config);
  // A box where the hand goes when joint 1 turns by 0.6 rad (away from
  // the arm at the start: the scene takes the arm's own points out).
  const JointVector goal = near_ready(0.9);
  std::vector<Eigen::Vector3d> cloud;
  safety::testing::add_box(&cloud, safety::testing::scene_tcp(near_ready(0.6)), Eigen::Vector3d::Constant(0.04));
  const safety::Scene scene =
      safety::Scene::build(cloud, robot::kReadyPose, robot::kMaxGripperOpening, safety::testing::test_scene_options()).value();
  safety::ChunkChecker checker = safety::ChunkChecker::create(scene, safety::CheckOptions{}).value();
  SafetyPathVerifier verifier(checker);
  JointMoveOptions options;
  options.goal = goal;
  options.rt = RtMode::kOff;
  options.pacer = &pacer;
  options.verifier = &verifier;
  const JointMoveReport r = run_joint_move(sim, options);
  ASSERT_FALSE(r.status.is_ok());
  EXPECT_TRUE(r.rejected);
  EXPECT_NE(r.status.message().find("collision check: rejected"), std::string::npos) << r.status.message();
  EXPECT_EQ(r.final_q, robot::kReadyPose);  // nothing moved
  EXPECT_EQ(r.error, targets::TargetError::kNone);
}

// A pacer that stalls once for 25 periods at tick 200.
class StallingPacer final : public targets::TickPacer {
 public:
  explicit StallingPacer(MonotonicPacer& clock) : clock_(clock) {}
  int wait_next_tick() noexcept override {
    const int elapsed = clock_.wait_next_tick();
    return ++ticks_ == 200 ? 26 : elapsed;
  }

 private:
  MonotonicPacer& clock_;
  int ticks_ = 0;
};

TEST(JointMove, AStallTheRobotStopsOnIsReportedWithTheLastTicks) {
  MonotonicPacer clock;
  StallingPacer stalling(clock);
  targets::SimConfig sim_config;
  sim_config.pacer = &stalling;
  targets::SimTarget sim(sim_config);
  JointMoveOptions options;
  options.goal = near_ready(0.5);
  options.rt = RtMode::kOff;
  options.pacer = &clock;
  options.report_ticks = 50;
  const JointMoveReport r = run_joint_move(sim, options);
  ASSERT_FALSE(r.status.is_ok());
  EXPECT_EQ(r.error, targets::TargetError::kCommunicationConstraintsViolation);
  EXPECT_NE(r.status.message().find("communication_constraints_violation"), std::string::npos) << r.status.message();
  ASSERT_EQ(r.last_ticks.size(), 50u);
  // The robot stopped on the stall: the loop's last tick is the one before
  // it (the 199th wake-up; its tick counts the machine's own missed ticks too).
  EXPECT_GE(r.last_ticks.back().tick, 198);
  EXPECT_LE(r.last_ticks.back().tick, 199 + r.missed_ticks);
  EXPECT_FALSE(r.timed_out);
}

}  // namespace
}  // namespace i2a::control
