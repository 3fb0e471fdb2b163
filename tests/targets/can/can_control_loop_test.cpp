// The project's 1 kHz loop (control/: ControlLoop + ChunkPlanner) driving the
// CAN arm through the RobotTarget interface, unchanged, with the arm's own
// description (RobotTarget::model(): OpenArm's joint ranges and limits from
// its config): a keypose chunk from rest is followed to its goal on the
// simulated OpenArm over the socketpair bus, the gripper action of the chunk
// fires, a joint whose limits are lower than the Franka's is driven inside
// them, and a bus fault mid-motion ends the run with the safe stop. The
// collision check (safety/, through control::SafetyPathVerifier) checks the
// chunks with the arm's own model: its chain and spheres, its IK, its ranges.
#include <gtest/gtest.h>

#include <cmath>
#include <utility>
#include <vector>

#include "control/chunk_planner.h"
#include "control/control_loop.h"
#include "control/safety_path_verifier.h"
#include "robot/arm_kinematics.h"
#include "safety/chunk_check.h"
#include "tests/safety/safety_test_util.h"
#include "targets/can/can_robot_target.h"
#include "tests/motion/tick_check.h"
#include "tests/targets/can/keypose_driver.h"
#include "tests/targets/can/sim_bus.h"

namespace i2a::can {
namespace {

using robot::JointVector;

using testing::KeyposeDriver;
using testing::keypose_goal_from;

TEST(CanControlLoop, KeyposeReachedThroughTheRobotTarget) {
  const ArmConfig c = testing::openarm_config();
  testing::SimBus bus(c);
  auto target = testing::make_target(bus, c);
  ASSERT_NE(target, nullptr);
  // OpenArm's own joint 4 range, not the Panda's [-3.07, -0.07].
  const robot::ArmModel& model = target->model();
  EXPECT_STREQ(model.name_cstr(), "openarm-v10-right");
  EXPECT_EQ(model.lower[3], 0.0);
  EXPECT_EQ(model.upper[3], 2.4);
  EXPECT_EQ(model.max_velocity[0], 8.0);
  targets::RobotState s;
  ASSERT_EQ(target->read_once(&s), targets::TargetError::kNone);
  control::ControlLoop loop(control::loop_config_for(*target));
  control::ChunkPlanner planner(loop, control::PlannerConfig{model});
  const JointVector goal = keypose_goal_from(s.q);
  ASSERT_GT(goal[3], 1.0);  // joint 4 where the Panda's range does not reach
  KeyposeDriver driver(loop, planner, goal, {4000, 0, true});
  ASSERT_EQ(target->run(driver), targets::TargetError::kNone) << target->last_fault().message.data();
  ASSERT_TRUE(driver.submit_status.is_ok()) << driver.submit_status.message();
  EXPECT_EQ(loop.counters().chunks_switched.load(), 1);
  EXPECT_EQ(loop.counters().limit_interventions.load(), 0);
  for (int j = 0; j < robot::kArmDof; ++j) {
    EXPECT_NEAR(driver.last.q_d[j], goal[j], 1e-9) << "joint " << j;
    EXPECT_NEAR(driver.last.q[j], goal[j], 0.01) << "joint " << j;  // the motors settle on their PD gains
  }
  // The chunk's gripper action waits in the loop's mailbox for the gripper thread.
  const targets::GripperCommand* front = loop.gripper_commands().front();
  ASSERT_NE(front, nullptr);
  const targets::GripperCommand g = *front;
  loop.gripper_commands().pop();
  EXPECT_EQ(target->gripper(g), targets::TargetError::kNone);
  EXPECT_NEAR(target->gripper_width(), 0.02, 0.003);
  const motion::testing::TickCheck check = motion::testing::check_ticks(model, driver.commands);
  EXPECT_TRUE(check.inside()) << check.describe();
}

// Joint 1 slower and gentler than any Franka joint: the loop and the planner
// keep to the CAN arm's own limits (every command inside them, the target
// refuses none); driven with the Panda's velocity, acceleration and jerk
// limits instead (on the arm's own ranges, as the loop did before the arm
// had a description of its own), the first command over joint 1's velocity
// limit is refused by the target and never sent.
ArmConfig slow_joint_1() {
  ArmConfig c = testing::openarm_config();
  MotorConfig& m = c.joints[0].motor;
  m.max_velocity = 0.5;      // Panda joint 1: 2.175 rad/s
  m.max_acceleration = 2.0;  // Panda: 15 rad/s^2
  m.max_jerk = 100.0;        // Panda: 7500 rad/s^3
  return c;
}

TEST(CanControlLoop, OwnLowerLimitsAreKeptAndTheFrankaOnesRefused) {
  for (const bool own : {true, false}) {
    SCOPED_TRACE(own ? "the CAN arm's own limits" : "the Panda's velocity, acceleration and jerk limits");
    const ArmConfig c = slow_joint_1();
    testing::SimBus bus(c);
    auto target = testing::make_target(bus, c);
    ASSERT_NE(target, nullptr);
    const robot::ArmModel& model = target->model();
    ASSERT_EQ(model.max_velocity[0], 0.5);
    ASSERT_EQ(model.max_acceleration[0], 2.0);
    ASSERT_EQ(model.max_jerk[0], 100.0);
    targets::RobotState s;
    ASSERT_EQ(target->read_once(&s), targets::TargetError::kNone);
    robot::ArmModel franka_speed = model;
    franka_speed.max_velocity = robot::panda_arm().max_velocity;
    franka_speed.max_acceleration = robot::panda_arm().max_acceleration;
    franka_speed.max_jerk = robot::panda_arm().max_jerk;
    franka_speed.lost_packet_ticks = robot::panda_arm().lost_packet_ticks;
    const robot::ArmModel& driven = own ? model : franka_speed;
    control::ControlLoop loop(control::LoopConfig{driven});
    control::ChunkPlanner planner(loop, control::PlannerConfig{driven});
    JointVector goal = s.q;
    goal[0] += 0.6;  // inside both ranges
    KeyposeDriver driver(loop, planner, goal, {5000, 0, true});
    const targets::TargetError e = target->run(driver);
    ASSERT_TRUE(driver.submit_status.is_ok()) << driver.submit_status.message();
    if (own) {
      ASSERT_EQ(e, targets::TargetError::kNone) << target->last_fault().message.data();
      EXPECT_NEAR(driver.last.q_d[0], goal[0], 1e-9);
      const motion::testing::TickCheck check = motion::testing::check_ticks(model, driver.commands);
      EXPECT_TRUE(check.inside()) << check.describe();
      double fastest = 0.0;
      for (size_t k = 1; k < driver.commands.size(); ++k) {
        fastest = std::max(fastest, std::fabs(driver.commands[k][0] - driver.commands[k - 1][0]) / 1e-3);
      }
      EXPECT_LE(fastest, 0.5);
      EXPECT_GT(fastest, 0.3);  // the limit is used, not a much slower one
    } else {
      EXPECT_EQ(e, targets::TargetError::kJointMotionGeneratorVelocityLimitsViolation);
      // The refused command is the last one the loop returned; the one before it is the last sent.
      ASSERT_GE(driver.commands.size(), 2u);
      const size_t n = driver.commands.size();
      EXPECT_GT(std::fabs(driver.commands[n - 1][0] - driver.commands[n - 2][0]) / 1e-3, 0.5);
      targets::RobotState after;
      target->read_once(&after);
      EXPECT_EQ(after.q_d[0], driver.commands[n - 2][0]);  // what the motors were last sent
    }
  }
}

// The keypose chunk through the collision check of the CAN arm's own model
// (its chain's spheres, lever arms, IK and ranges; the scene in the arm's
// base frame, the table 2 cm below the base): in free space it is checked,
// accepted and followed to its goal; with a box where the elbow (link4)
// passes half-way, the planner refuses it, names the link, and the arm
// never moves.
TEST(CanControlLoop, ChunksAreCollisionCheckedWithTheArmsOwnModel) {
  for (const bool blocked : {false, true}) {
    SCOPED_TRACE(blocked ? "a box in the elbow's way" : "free space");
    const ArmConfig c = testing::openarm_config();
    testing::SimBus bus(c);
    auto target = testing::make_target(bus, c);
    ASSERT_NE(target, nullptr);
    const robot::ArmModel& model = target->model();
    targets::RobotState s;
    ASSERT_EQ(target->read_once(&s), targets::TargetError::kNone);
    const JointVector goal = keypose_goal_from(s.q);

    safety::SceneOptions so;
    so.arm = model;
    so.base = Eigen::Isometry3d::Identity();
    so.table_z = -0.02;
    std::vector<Eigen::Vector3d> cloud;
    JointVector mid;
    for (int j = 0; j < robot::kArmDof; ++j) mid[j] = 0.5 * (s.q[j] + goal[j]);
    const robot::LinkFrames at_mid = robot::arm_forward_kinematics(model, mid);
    const std::array<double, 3>& elbow = model.chain.spheres[3][0].center;
    const Eigen::Vector3d box = at_mid.link[4] * Eigen::Vector3d(elbow[0], elbow[1], elbow[2]);
    if (blocked) safety::testing::add_box(&cloud, box, Eigen::Vector3d(0.04, 0.04, 0.04));
    cloud.push_back(Eigen::Vector3d(1.0, 1.0, 1.0));  // a scene is never empty: one far point
    const safety::Scene scene = safety::Scene::build(cloud, s.q, target->gripper_width(), so).value();
    safety::CheckOptions co;
    co.model = model;
    safety::ChunkChecker checker = safety::ChunkChecker::create(scene, co).value();
    control::SafetyPathVerifier verifier(checker);

    control::ControlLoop loop(control::loop_config_for(*target));
    control::ChunkPlanner planner(loop, control::PlannerConfig{model}, &verifier);
    KeyposeDriver driver(loop, planner, goal, {blocked ? 300 : 4000, 0, true});
    ASSERT_EQ(target->run(driver), targets::TargetError::kNone) << target->last_fault().message.data();
    EXPECT_EQ(verifier.paths_checked(), 1);
    if (!blocked) {
      ASSERT_TRUE(driver.submit_status.is_ok()) << driver.submit_status.message();
      EXPECT_TRUE(verifier.last_verdict().accepted) << safety::verdict_summary(verifier.last_verdict());
      EXPECT_GT(verifier.last_verdict().states_checked, 1);
      for (int j = 0; j < robot::kArmDof; ++j) EXPECT_NEAR(driver.last.q_d[j], goal[j], 1e-9) << "joint " << j;
    } else {
      EXPECT_FALSE(driver.submit_status.is_ok());
      EXPECT_TRUE(driver.submit_result.rejected);
      const safety::Verdict& v = verifier.last_verdict();
      ASSERT_FALSE(v.accepted);
      EXPECT_EQ(v.reason, safety::Reason::kCollision) << safety::verdict_summary(v);
      EXPECT_EQ(std::string(v.body).rfind("link", 0), 0u) << v.body;
      EXPECT_NE(driver.submit_status.message().find(v.body), std::string::npos) << driver.submit_status.message();
      EXPECT_EQ(loop.counters().chunks_switched.load(), 0);
      for (int j = 0; j < robot::kArmDof; ++j) EXPECT_EQ(driver.last.q_d[j], s.q[j]) << "joint " << j;
    }
  }
}

TEST(CanControlLoop, BusFaultMidMotionStopsSafely) {
  ArmConfig c = testing::openarm_config();
  SimFault f;
  f.kind = SimFaultKind::kErrorState;
  f.motor = 2;
  f.after_commands = 600;
  testing::SimBus bus(c, f);
  auto target = testing::make_target(bus, c);
  ASSERT_NE(target, nullptr);
  targets::RobotState s;
  ASSERT_EQ(target->read_once(&s), targets::TargetError::kNone);
  control::ControlLoop loop(control::loop_config_for(*target));
  control::ChunkPlanner planner(loop, control::PlannerConfig{target->model()});
  KeyposeDriver driver(loop, planner, keypose_goal_from(s.q), {4000, 0, true});
  EXPECT_EQ(target->run(driver), targets::TargetError::kControlError);
  EXPECT_EQ(target->last_fault().kind, BusFaultKind::kMotorError);
  const SimulatedMotors& sim = bus.finish();
  for (size_t i = 0; i < sim.motor_count(); ++i) {
    EXPECT_EQ(sim.motor(i).last_kinds[0], ReceivedKind::kDisable) << i;
    EXPECT_EQ(sim.motor(i).last_mit.kp, 0.0) << i;
  }
}

}  // namespace
}  // namespace i2a::can
