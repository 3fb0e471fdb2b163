// The world's stated rules (world_sim.h): closing on an object between the
// fingers attaches it, the held object follows the hand, opening releases it
// and it settles on the surface below (table, another object's top, a cup's
// floor, the floor when off the table = failure); contacts of the robot or
// the held object are recorded as failures, never passed over.
#include <gtest/gtest.h>

#include <cmath>

#include "robot/franka_model.h"
#include "tests/world/arm_moves.h"
#include "world/expert.h"
#include "world/world_sim.h"

namespace i2a::world {
namespace {

using namespace i2a::world::testing;

// Two objects: a 4 cm wide box to grasp at (0.15, 0, table) and a wide flat box at (0.15, 0.2).
Scene two_boxes() {
  Scene s;
  const double t = s.table.height;
  s.object_count = 2;
  s.objects[0].shape = Shape::box(0.02, 0.03, 0.06);
  s.objects[0].pose = at(0.15, 0.0, t);
  s.objects[1].shape = Shape::box(0.06, 0.06, 0.03);
  s.objects[1].pose = at(0.15, 0.2, t);
  s.task.action = 0;
  s.task.anchor = 1;
  return s;
}

TEST(WorldRules, CloseAttachesOpenReleasesAndSettlesOnTheTable) {
  Scene s = two_boxes();
  Result<WorldSim> created = WorldSim::create(s, robot::kReadyPose, 0.08);
  ASSERT_TRUE(created.is_ok()) << created.status().message();
  WorldSim& w = created.value();
  robot::JointVector q = robot::kReadyPose;
  const double top = s.table.height + 0.06;
  // Fingers across the box's x (4 cm): the hand's y along world x, yaw pi/2.
  move_to(&w, &q, tcp_down(V(0.15, 0.0, top + 0.1), std::numbers::pi / 2), 0.08);
  move_to(&w, &q, tcp_down(V(0.15, 0.003, top - 0.015), std::numbers::pi / 2), 0.08);
  EXPECT_EQ(w.held(), -1);
  gripper(&w, q, 0.0);
  ASSERT_EQ(w.held(), 0) << "closing with the box between the fingers attaches it";
  EXPECT_NEAR(w.opening(), 0.04, 1e-6) << "the fingers stop on the box";
  const Eigen::Isometry3d in_hand = w.frames().hand.inverse() * w.scene().objects[0].pose;
  // Lift 10 cm and carry 5 cm: the box keeps its pose in the hand.
  move_to(&w, &q, tcp_down(V(0.10, 0.0, top + 0.1), std::numbers::pi / 2), 0.0);
  const Eigen::Isometry3d still = w.frames().hand.inverse() * w.scene().objects[0].pose;
  EXPECT_LT((still.matrix() - in_hand.matrix()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_GT(w.scene().objects[0].pose.translation().z(), s.table.height + 0.05);
  // Open 10 cm above the table: it drops and stands on the table, yaw kept.
  const double yaw_before = std::atan2(w.scene().objects[0].pose.linear()(1, 0), w.scene().objects[0].pose.linear()(0, 0));
  gripper(&w, q, 0.08);
  EXPECT_EQ(w.held(), -1);
  EXPECT_EQ(w.last_support(), kTableId);
  // The lowest bottom point lands on the surface; the origin may sit a few
  // micrometres above it (the hand's tilt within the IK's 1 mrad tolerance).
  EXPECT_NEAR(w.scene().objects[0].pose.translation().z(), s.table.height, 1e-5);
  EXPECT_NEAR(std::atan2(w.scene().objects[0].pose.linear()(1, 0), w.scene().objects[0].pose.linear()(0, 0)), yaw_before, 1e-9);
  EXPECT_EQ(w.first_failure().kind, FailureKind::kNone) << describe(w.first_failure());
}

TEST(WorldRules, ClosingOnNothingGraspsNothing) {
  Scene s = two_boxes();
  WorldSim w = WorldSim::create(s, robot::kReadyPose, 0.08).value();
  robot::JointVector q = robot::kReadyPose;
  move_to(&w, &q, tcp_down(V(0.0, -0.2, s.table.height + 0.1), 0.0), 0.08);
  gripper(&w, q, 0.0);
  EXPECT_EQ(w.held(), -1);
  EXPECT_NEAR(w.opening(), 0.0, 1e-12);
  EXPECT_EQ(w.first_failure().kind, FailureKind::kNone);
}

TEST(WorldRules, ReleasedObjectSettlesOnTheObjectBelowAndInsideACup) {
  // On top of the flat box (3 cm tall).
  Scene s = two_boxes();
  WorldSim w = WorldSim::create(s, robot::kReadyPose, 0.08).value();
  robot::JointVector q = robot::kReadyPose;
  const double top = s.table.height + 0.06;
  move_to(&w, &q, tcp_down(V(0.15, 0.0, top + 0.1), std::numbers::pi / 2), 0.08);
  move_to(&w, &q, tcp_down(V(0.15, 0.0, top - 0.015), std::numbers::pi / 2), 0.08);
  gripper(&w, q, 0.0);
  ASSERT_EQ(w.held(), 0);
  move_to(&w, &q, tcp_down(V(0.15, 0.0, top + 0.06), std::numbers::pi / 2), 0.0);
  move_to(&w, &q, tcp_down(V(0.15, 0.2, top + 0.06), std::numbers::pi / 2), 0.0);
  gripper(&w, q, 0.08);
  EXPECT_EQ(w.last_support(), 1);
  EXPECT_NEAR(w.scene().objects[0].pose.translation().z(), s.table.height + 0.03, 1e-5);
  EXPECT_EQ(w.first_failure().kind, FailureKind::kNone) << describe(w.first_failure());

  // Into a cup: it lands on the inner floor (8 mm), not on the rim.
  Scene c = two_boxes();
  c.objects[1].shape = Shape::cup(0.05, 0.044, 0.04, 0.008);
  WorldSim wc = WorldSim::create(c, robot::kReadyPose, 0.08).value();
  q = robot::kReadyPose;
  move_to(&wc, &q, tcp_down(V(0.15, 0.0, top + 0.1), std::numbers::pi / 2), 0.08);
  move_to(&wc, &q, tcp_down(V(0.15, 0.0, top - 0.015), std::numbers::pi / 2), 0.08);
  gripper(&wc, q, 0.0);
  move_to(&wc, &q, tcp_down(V(0.15, 0.0, top + 0.06), std::numbers::pi / 2), 0.0);
  move_to(&wc, &q, tcp_down(V(0.15, 0.2, top + 0.06), std::numbers::pi / 2), 0.0);
  gripper(&wc, q, 0.08);
  EXPECT_EQ(wc.last_support(), 1);
  EXPECT_NEAR(wc.scene().objects[0].pose.translation().z(), c.table.height + 0.008, 1e-5);
}

TEST(WorldRules, ObjectReleasedOffTheTableFallsToTheFloorAndFails) {
  Scene s = two_boxes();
  s.table.max.x() = 0.17;  // the box stands near the table's edge
  WorldSim w = WorldSim::create(s, robot::kReadyPose, 0.08).value();
  robot::JointVector q = robot::kReadyPose;
  const double top = s.table.height + 0.06;
  move_to(&w, &q, tcp_down(V(0.15, 0.0, top + 0.1), std::numbers::pi / 2), 0.08);
  move_to(&w, &q, tcp_down(V(0.15, 0.0, top - 0.015), std::numbers::pi / 2), 0.08);
  gripper(&w, q, 0.0);
  move_to(&w, &q, tcp_down(V(0.15, 0.0, top + 0.06), std::numbers::pi / 2), 0.0);
  move_to(&w, &q, tcp_down(V(0.30, 0.0, top + 0.06), std::numbers::pi / 2), 0.0);
  gripper(&w, q, 0.08);
  EXPECT_EQ(w.last_support(), kFloorId);
  EXPECT_NEAR(w.scene().objects[0].pose.translation().z(), 0.0, 1e-5);
  EXPECT_EQ(w.first_failure().kind, FailureKind::kFellOffTable);
}

TEST(WorldRules, RobotAndHeldObjectContactsAreRecorded) {
  // The fingers driven down onto the box's top (no grasp): a contact.
  Scene s = two_boxes();
  WorldSim w = WorldSim::create(s, robot::kReadyPose, 0.08).value();
  robot::JointVector q = robot::kReadyPose;
  const double top = s.table.height + 0.06;
  move_to(&w, &q, tcp_down(V(0.15, 0.0, top + 0.1), 0.0), 0.0);
  EXPECT_EQ(w.first_failure().kind, FailureKind::kNone);
  move_to(&w, &q, tcp_down(V(0.15, 0.0, top - 0.01), 0.0), 0.0);
  EXPECT_EQ(w.first_failure().kind, FailureKind::kRobotObject) << describe(w.first_failure());
  EXPECT_EQ(w.first_failure().object, 0);
  EXPECT_GT(w.contact_steps(), 0);

  // The fingers into the table.
  WorldSim wt = WorldSim::create(s, robot::kReadyPose, 0.08).value();
  q = robot::kReadyPose;
  move_to(&wt, &q, tcp_down(V(0.0, -0.2, s.table.height + 0.05), 0.0), 0.0);
  EXPECT_EQ(wt.first_failure().kind, FailureKind::kNone);
  move_to(&wt, &q, tcp_down(V(0.0, -0.2, s.table.height + 0.002), 0.0), 0.0);
  EXPECT_EQ(wt.first_failure().kind, FailureKind::kRobotTable) << describe(wt.first_failure());

  // The held box carried low through the flat box.
  WorldSim wh = WorldSim::create(s, robot::kReadyPose, 0.08).value();
  q = robot::kReadyPose;
  move_to(&wh, &q, tcp_down(V(0.15, 0.0, top + 0.1), std::numbers::pi / 2), 0.08);
  move_to(&wh, &q, tcp_down(V(0.15, 0.0, top - 0.015), std::numbers::pi / 2), 0.08);
  gripper(&wh, q, 0.0);
  ASSERT_EQ(wh.held(), 0);
  move_to(&wh, &q, tcp_down(V(0.15, 0.0, top + 0.005), std::numbers::pi / 2), 0.0);
  EXPECT_EQ(wh.first_failure().kind, FailureKind::kNone) << describe(wh.first_failure());
  move_to(&wh, &q, tcp_down(V(0.15, 0.2, top + 0.005), std::numbers::pi / 2), 0.0);
  EXPECT_EQ(wh.first_failure().kind, FailureKind::kHeldObject) << describe(wh.first_failure());
  EXPECT_EQ(wh.first_failure().object, 1);
}

TEST(WorldRules, BadInputIsRefused) {
  Scene s = two_boxes();
  robot::JointVector bad = robot::kReadyPose;
  bad[3] = std::nan("");
  EXPECT_FALSE(WorldSim::create(s, bad, 0.08).is_ok());
  EXPECT_FALSE(WorldSim::create(s, robot::kReadyPose, 0.2).is_ok());
  Scene empty;
  EXPECT_FALSE(WorldSim::create(empty, robot::kReadyPose, 0.08).is_ok());
}

}  // namespace
}  // namespace i2a::world
