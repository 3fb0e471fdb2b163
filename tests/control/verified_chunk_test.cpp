// The planner with the real collision check (control/safety_path_verifier.h):
// the path checked is the one built from the running trajectory's state at
// the switch tick, so a blend from a moving start that clips a box the
// straight path misses is rejected, and the loop then stops inside the
// limits on its running (checked) path; the same blend without the box is
// accepted and followed. Gripper commands reach the check as events on the
// path's waypoints, with the opening the commands fired before leave.
// Everything runs in one thread on the simulator, so it is deterministic.
#include <gtest/gtest.h>

#include <memory>
#include <vector>

#include "control/chunk_planner.h"
#include "control/control_loop.h"
#include "control/safety_path_verifier.h"
#include "robot/franka_model.h"
#include "safety/chunk_check.h"
#include "safety/scene.h"
#include "targets/sim/sim_target.h"
#include "tests/control/loop_driver.h"
#include "tests/motion/tick_check.h"
#include "tests/safety/safety_test_util.h"

namespace i2a::control {
namespace {

using robot::JointVector;
using robot::kArmDof;
using testing::ScriptedLoop;

// The planner's verifier can change between chunks (each observation
// builds a new scene); this forwards to the current one and keeps what it
// was asked to check.
class SceneVerifier final : public PathVerifier {
 public:
  PathVerifier* current = nullptr;
  std::vector<motion::JointPath> paths;
  std::vector<double> openings;
  std::vector<std::vector<WaypointGripper>> gripper;
  Status verify(const motion::JointPath& path, double start_opening, std::span<const WaypointGripper> g) override {
    paths.push_back(path);
    openings.push_back(start_opening);
    gripper.emplace_back(g.begin(), g.end());
    return current != nullptr ? current->verify(path, start_opening, g) : Status::ok();
  }
};

struct Checked {
  std::unique_ptr<safety::Scene> scene;
  std::unique_ptr<safety::ChunkChecker> checker;
  std::unique_ptr<SafetyPathVerifier> verifier;
};

Checked checked_scene(const std::vector<Eigen::Vector3d>& cloud) {
  Checked c;
  c.scene = std::make_unique<safety::Scene>(
      safety::Scene::build(cloud, robot::kReadyPose, robot::kMaxGripperOpening, safety::testing::test_scene_options()).value());
  c.checker = std::make_unique<safety::ChunkChecker>(safety::ChunkChecker::create(*c.scene, safety::CheckOptions{}).value());
  c.verifier = std::make_unique<SafetyPathVerifier>(*c.checker);
  return c;
}

// A 4 cm box where the blend below swings the hand: the arm turns about
// joint 1 from the ready pose, and 55 ms in (still speeding up, 0.7 rad/s)
// a keypose that lowers it (joints 1, 2 and 4) takes over. The blended path
// keeps turning about joint 1 for a while (the motion's direction at the
// switch), 10 cm of TCP off the straight path from the same state.
const Eigen::Vector3d kBoxCentre(0.0525, 0.1743, 1.2765);
constexpr double kBoxSize = 0.04;
constexpr int64_t kFirstTick = 5, kSecondTick = 60;

JointVector first_goal() {
  JointVector q = robot::kReadyPose;
  q[0] += 0.9;
  return q;
}
JointVector second_goal(const JointVector& observed) {
  JointVector q = observed;
  q[0] += 0.4;
  q[1] += 1.0;
  q[3] += 1.2;
  return q;
}

struct TwoChunks {
  std::unique_ptr<ScriptedLoop> driver;
  targets::TargetError error = targets::TargetError::kNone;
  Status first, second;
  SubmitResult second_result;
  JointVector second_waypoint{};
};

// Chunk 1 is checked against `first_scene`, chunk 2 (the blend) against
// `second_scene` (null: not checked).
TwoChunks run(ControlLoop& loop, SceneVerifier& verifier, PathVerifier* first_scene, PathVerifier* second_scene,
        int64_t ticks) {
  TwoChunks r;
  targets::SimTarget sim(targets::SimConfig{});
  ChunkPlanner planner(loop, PlannerConfig{}, &verifier);
  const JointVector goal = first_goal();
  r.driver = std::make_unique<ScriptedLoop>(loop, [&](int64_t tick, const targets::RobotState& s) {
    loop.heartbeat();
    SubmitResult ignored;
    if (tick == kFirstTick) {
      verifier.current = first_scene;
      r.first = planner.submit(std::span<const JointVector>(&goal, 1), tick, s.q, &ignored);
    }
    if (tick == kSecondTick) {
      verifier.current = second_scene;
      r.second_waypoint = second_goal(s.q);
      r.second = planner.submit(std::span<const JointVector>(&r.second_waypoint, 1), tick, s.q, &r.second_result);
    }
  }, ticks);
  r.error = sim.run(*r.driver);
  return r;
}

std::vector<Eigen::Vector3d> box_cloud() {
  std::vector<Eigen::Vector3d> cloud;
  safety::testing::add_box(&cloud, kBoxCentre, Eigen::Vector3d::Constant(kBoxSize));
  return cloud;
}

TEST(VerifiedChunk, ABlendThatClipsABoxIsRejectedAndTheLoopStopsInsideTheLimits) {
  Checked free_space = checked_scene({Eigen::Vector3d(0.6, -0.5, 0.9)});  // one far point
  Checked with_box = checked_scene(box_cloud());
  ControlLoop loop(LoopConfig{});
  SceneVerifier verifier;
  TwoChunks r = run(loop, verifier, free_space.verifier.get(), with_box.verifier.get(), 2500);
  ASSERT_TRUE(r.first.is_ok()) << r.first.message();
  ASSERT_FALSE(r.second.is_ok());
  EXPECT_NE(r.second.message().find("collision check: rejected: collision of"), std::string::npos) << r.second.message();
  EXPECT_TRUE(r.second_result.rejected);
  EXPECT_FALSE(r.second_result.stop_first);  // the blended path was what got checked
  ASSERT_EQ(verifier.paths.size(), 2u);
  const motion::JointPath& blend = verifier.paths[1];
  const safety::Verdict& verdict = with_box.verifier->last_verdict();
  EXPECT_EQ(verdict.reason, safety::Reason::kCollision);
  EXPECT_EQ(verdict.obstacle_kind, safety::ObstacleKind::kPoint);
  // It was a blend from a moving start...
  double start_speed = 0.0;
  for (int j = 0; j < kArmDof; ++j) start_speed += blend.start().dq_ds[j] * blend.start().dq_ds[j];
  EXPECT_GT(start_speed, 0.99);
  // ...whose straight counterpart from the same state misses the box, as
  // does the running chunk's whole path (so its stop is free too).
  motion::JointPath straight;
  motion::PathStart at_rest;
  at_rest.q = blend.start().q;
  ASSERT_TRUE(straight.build(at_rest, std::span<const JointVector>(&r.second_waypoint, 1)).is_ok());
  EXPECT_TRUE(with_box.checker->check_path(straight, safety::PathGripper{}).accepted);
  const safety::Verdict running = with_box.checker->check_path(verifier.paths[0], safety::PathGripper{});
  EXPECT_TRUE(running.accepted) << safety::verdict_summary(running);

  // The loop braked on the rejection and came to rest inside the limits.
  EXPECT_EQ(r.error, targets::TargetError::kNone) << targets::target_error_name(r.error);
  EXPECT_EQ(loop.counters().brakes.load(), 1);
  EXPECT_EQ(loop.counters().chunks_switched.load(), 1);
  EXPECT_EQ(loop.counters().limit_interventions.load(), 0);
  const auto check = motion::testing::check_ticks(robot::panda_arm(), r.driver->commands);
  EXPECT_TRUE(check.inside()) << check.describe();
  const auto& commands = r.driver->commands;
  EXPECT_EQ(commands[commands.size() - 200], commands.back());  // at rest
  EXPECT_LT(commands.back()[0], first_goal()[0] - 0.3);        // stopped short of the first goal
  EXPECT_EQ(loop.status().mode, ControlMode::kHold);
}

TEST(VerifiedChunk, TheSameBlendWithoutTheBoxIsAcceptedAndFollowed) {
  Checked free_space = checked_scene({Eigen::Vector3d(0.6, -0.5, 0.9)});
  ControlLoop loop(LoopConfig{});
  SceneVerifier verifier;
  TwoChunks r = run(loop, verifier, free_space.verifier.get(), free_space.verifier.get(), 4000);
  ASSERT_TRUE(r.first.is_ok()) << r.first.message();
  ASSERT_TRUE(r.second.is_ok()) << r.second.message();
  EXPECT_TRUE(r.second_result.blended);
  EXPECT_FALSE(r.second_result.rejected);
  EXPECT_EQ(free_space.verifier->paths_checked(), 2);
  EXPECT_EQ(r.error, targets::TargetError::kNone) << targets::target_error_name(r.error);
  EXPECT_EQ(loop.counters().chunks_switched.load(), 2);
  EXPECT_EQ(loop.counters().brakes.load(), 0);
  const auto check = motion::testing::check_ticks(robot::panda_arm(), r.driver->commands);
  EXPECT_TRUE(check.inside()) << check.describe();
  double err = 0.0;
  for (int j = 0; j < kArmDof; ++j) err = std::max(err, std::abs(r.driver->commands.back()[j] - r.second_waypoint[j]));
  EXPECT_LT(err, 1e-12);
}

TEST(VerifiedChunk, GripperCommandsReachTheCheckAsEventsWithTheOpeningBeforeTheSwitch) {
  ControlLoop loop(LoopConfig{robot::panda_arm(), 300, 150, 0.08});
  SceneVerifier verifier;  // records only
  targets::SimTarget sim(targets::SimConfig{});
  ChunkPlanner planner(loop, PlannerConfig{}, &verifier);
  targets::GripperCommand grasp;
  grasp.kind = targets::GripperCommand::Kind::kGrasp;
  grasp.width = 0.03;
  targets::GripperCommand open;
  open.kind = targets::GripperCommand::Kind::kMove;
  open.width = 0.08;
  JointVector a = robot::kReadyPose, b = robot::kReadyPose, c = robot::kReadyPose;
  a[0] += 0.1;
  b[0] += 0.2;
  c[0] += 0.2;
  c[1] += 0.1;
  std::vector<Status> results;
  ScriptedLoop driver(loop, [&](int64_t tick, const targets::RobotState& s) {
    loop.heartbeat();
    SubmitResult ignored;
    if (tick == 5) {
      // Grasp once `a` is reached, then go on to `b`.
      const std::vector<JointVector> w = {a, b};
      const std::pair<int, targets::GripperCommand> g[] = {{0, grasp}};
      results.push_back(planner.submit(w, tick, s.q, &ignored, g));
    }
    if (tick == 1500) {
      // From rest at `b`: the first waypoint (`b` itself) is passed, so its
      // command moves to the start (-1); the open at `c` stays on waypoint 0.
      const std::vector<JointVector> w = {b, c};
      const std::pair<int, targets::GripperCommand> g[] = {{0, grasp}, {1, open}};
      results.push_back(planner.submit(w, tick, s.q, &ignored, g));
    }
  }, 2500);
  ASSERT_EQ(sim.run(driver), targets::TargetError::kNone);
  ASSERT_EQ(results.size(), 2u);
  for (const Status& st : results) EXPECT_TRUE(st.is_ok()) << st.message();
  ASSERT_EQ(verifier.openings.size(), 2u);
  EXPECT_EQ(verifier.openings[0], 0.08);  // the loop's configured opening
  EXPECT_EQ(verifier.openings[1], 0.03);  // after the grasp fired
  ASSERT_EQ(verifier.gripper[0].size(), 1u);
  EXPECT_EQ(verifier.gripper[0][0].waypoint, 0);
  ASSERT_EQ(verifier.gripper[1].size(), 2u);
  EXPECT_EQ(verifier.gripper[1][0].waypoint, -1);
  EXPECT_EQ(verifier.gripper[1][1].waypoint, 0);
  EXPECT_EQ(verifier.gripper[1][1].command.kind, targets::GripperCommand::Kind::kMove);
  // The check's events for those commands.
  std::array<safety::GripperEvent, 4> events{};
  ASSERT_EQ(gripper_events(verifier.gripper[1], events), 2u);
  EXPECT_EQ(events[0].kind, safety::GripperEvent::Kind::kClose);
  EXPECT_EQ(events[0].waypoint, -1);
  EXPECT_EQ(events[1].kind, safety::GripperEvent::Kind::kOpen);
  EXPECT_EQ(events[1].width, 0.08);
  targets::GripperCommand homing, stop;
  homing.kind = targets::GripperCommand::Kind::kHoming;
  stop.kind = targets::GripperCommand::Kind::kStop;
  const WaypointGripper more[] = {{2, homing}, {3, stop}};
  ASSERT_EQ(gripper_events(more, events), 1u);
  EXPECT_EQ(events[0].kind, safety::GripperEvent::Kind::kOpen);
  EXPECT_EQ(events[0].width, robot::kMaxGripperOpening);
}

}  // namespace
}  // namespace i2a::control
