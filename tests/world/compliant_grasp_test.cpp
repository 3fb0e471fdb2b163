// The compliant grasp (docs/world.md, rule 2; world/compliant_grasp.h): the
// first pad to touch pushes the object along the closing axis and turns a
// box onto the pads until both touch, then the object is attached centred;
// what the rule cannot centre is a recorded failure with a named reason.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "robot/franka_collision_model.h"
#include "tests/world/arm_moves.h"
#include "world/compliant_grasp.h"
#include "world/world_sim.h"

namespace i2a::world {
namespace {

using namespace i2a::world::testing;

constexpr double kDeg = std::numbers::pi / 180.0;
// The fingers close along world x (tcp_down's yaw pi/2: the hand's y is +x).
constexpr double kAcrossX = std::numbers::pi / 2;
// The IK reaches a pose to 0.1 mm and 1 mrad: the centred pose is checked to
// 0.3 mm and 2 mrad.
constexpr double kPositionTolerance = 0.0003;
constexpr double kAngleTolerance = 0.002;
// A push moves the object along the closing axis, which the IK leaves within
// 1 mrad of world x: up to 2e-5 m sideways for 2 cm.
constexpr double kAcrossDrift = 3e-5;

// The object to grasp at (0.15, 0) on the table, and a far flat box.
Scene scene_with(const Shape& shape, double yaw = 0.0) {
  Scene s;
  const double t = s.table.height;
  s.object_count = 2;
  s.objects[0].shape = shape;
  s.objects[0].pose = at(0.15, 0.0, t, yaw);
  s.objects[1].shape = Shape::box(0.06, 0.06, 0.03);
  s.objects[1].pose = at(0.15, 0.25, t);
  s.task.action = 0;
  s.task.anchor = 1;
  return s;
}

const Shape kBox = Shape::box(0.02, 0.03, 0.06);  // 4 cm across the pads, 6 cm along them
const Shape kCylinder = Shape::cylinder(0.02, 0.06);

double yaw_of(const Eigen::Isometry3d& p) { return std::atan2(p.linear()(1, 0), p.linear()(0, 0)); }

struct Grasped {
  WorldSim world;
  robot::JointVector q;
  Eigen::Isometry3d tcp;
};

// Down to `tcp` with the fingers open (10 cm above first), then close.
Grasped close_at(const Scene& s, const V& tcp_position, double closing_yaw = kAcrossX, double dt = 0.02) {
  WorldSim w = WorldSim::create(s, robot::kReadyPose, 0.08).value();
  robot::JointVector q = robot::kReadyPose;
  move_to(&w, &q, tcp_down(tcp_position + V(0.0, 0.0, 0.1), closing_yaw), 0.08);
  move_to(&w, &q, tcp_down(tcp_position, closing_yaw), 0.08);
  EXPECT_EQ(w.first_failure().kind, FailureKind::kNone) << "on the way down: " << describe(w.first_failure());
  gripper(&w, q, 0.0, dt);
  return Grasped{w, q, w.tcp()};
}

TEST(CompliantGrasp, PadConstantsMatchTheFingerBoxes) {
  EXPECT_EQ(kPadHalfWidth, robot::finger_boxes()[0].half_extent.x());
  EXPECT_EQ(kPadHalfWidth, robot::finger_boxes()[1].half_extent.x());
}

TEST(CompliantGrasp, OffCentreBoxIsPushedBetweenThePadsAndAttachedCentred) {
  const Scene s = scene_with(kBox);
  const double grasp_z = s.table.height + 0.06 - 0.015;
  for (double off : {0.003, -0.004, 0.01, -0.012}) {
    SCOPED_TRACE("TCP " + std::to_string(off * 1000) + " mm off along the closing axis");
    Grasped g = close_at(s, V(0.15 + off, 0.0, grasp_z));
    ASSERT_EQ(g.world.held(), 0) << describe(g.world.first_failure());
    EXPECT_EQ(g.world.first_failure().kind, FailureKind::kNone) << describe(g.world.first_failure());
    EXPECT_NEAR(g.world.opening(), 0.04, 1e-4) << "the fingers stop on the box's faces";
    const Eigen::Isometry3d& box = g.world.scene().objects[0].pose;
    // Centred on the TCP along the closing axis, not moved along the pads, yaw kept.
    EXPECT_NEAR(box.translation().x(), g.tcp.translation().x(), kPositionTolerance);
    EXPECT_NEAR(box.translation().x(), 0.15 + off, kPositionTolerance);
    EXPECT_NEAR(box.translation().y(), 0.0, kAcrossDrift);
    EXPECT_NEAR(box.translation().z(), s.table.height, 1e-6);
    EXPECT_NEAR(yaw_of(box), 0.0, kAngleTolerance);
  }
}

TEST(CompliantGrasp, OffCentreCylinderIsCentredAlongTheClosingAxisOnly) {
  const Scene s = scene_with(kCylinder);
  const double grasp_z = s.table.height + 0.06 - 0.015;
  struct Case {
    double across, along;
  };
  // Off along the closing axis, and along the pads (the flat pads grip the
  // diameter wherever it lies within their 22 mm; the old chord rule's pads
  // went into the cylinder there).
  for (const Case c : {Case{0.004, 0.0}, Case{-0.01, 0.0}, Case{0.0, 0.006}, Case{0.008, -0.009}}) {
    SCOPED_TRACE("TCP " + std::to_string(c.across * 1000) + " mm across, " + std::to_string(c.along * 1000) + " mm along the pads");
    Grasped g = close_at(s, V(0.15 + c.across, c.along, grasp_z));
    ASSERT_EQ(g.world.held(), 0) << describe(g.world.first_failure());
    EXPECT_EQ(g.world.first_failure().kind, FailureKind::kNone) << describe(g.world.first_failure());
    EXPECT_NEAR(g.world.opening(), 0.04, 1e-4);
    const Eigen::Isometry3d& cyl = g.world.scene().objects[0].pose;
    EXPECT_NEAR(cyl.translation().x(), g.tcp.translation().x(), kPositionTolerance);
    EXPECT_NEAR(cyl.translation().y(), 0.0, kAcrossDrift) << "flat pads do not slide it along them";
  }
}

TEST(CompliantGrasp, PushedObjectIsCarriedReleasedAndSettlesAsBefore) {
  const Scene s = scene_with(kBox);
  const double top = s.table.height + 0.06;
  Grasped g = close_at(s, V(0.16, 0.0, top - 0.015));
  ASSERT_EQ(g.world.held(), 0) << describe(g.world.first_failure());
  const Eigen::Isometry3d in_hand = g.world.frames().hand.inverse() * g.world.scene().objects[0].pose;
  move_to(&g.world, &g.q, tcp_down(V(0.10, 0.05, top + 0.1), kAcrossX), 0.0);
  const Eigen::Isometry3d still = g.world.frames().hand.inverse() * g.world.scene().objects[0].pose;
  EXPECT_LT((still.matrix() - in_hand.matrix()).cwiseAbs().maxCoeff(), 1e-12);
  gripper(&g.world, g.q, 0.08);
  EXPECT_EQ(g.world.held(), -1);
  EXPECT_EQ(g.world.last_support(), kTableId);
  EXPECT_NEAR(g.world.scene().objects[0].pose.translation().z(), s.table.height, 1e-5);
  EXPECT_NEAR(g.world.scene().objects[0].pose.translation().x(), 0.10, 0.001);
  EXPECT_EQ(g.world.first_failure().kind, FailureKind::kNone) << describe(g.world.first_failure());
}

TEST(CompliantGrasp, BoxIsSqueezedOntoTheFacesOfTheNearerWidthMinimum) {
  // The 4 x 6 cm box: its width between the pads is largest with u at
  // atan(3 / 2) = 56.3 deg from the closing axis; below that the squeeze
  // ends on the 4 cm faces' pair (opening 4 cm), above it on the other.
  for (double yaw : {10.0 * kDeg, -10.0 * kDeg, 40.0 * kDeg, -44.0 * kDeg, 70.0 * kDeg, 80.0 * kDeg}) {
    SCOPED_TRACE("box yaw " + std::to_string(yaw / kDeg) + " deg");
    const Scene s = scene_with(kBox, yaw);
    Grasped g = close_at(s, V(0.155, 0.0, s.table.height + 0.045));
    ASSERT_EQ(g.world.held(), 0) << describe(g.world.first_failure());
    EXPECT_EQ(g.world.first_failure().kind, FailureKind::kNone) << describe(g.world.first_failure());
    const Eigen::Isometry3d& box = g.world.scene().objects[0].pose;
    const bool other_pair = std::abs(yaw) > std::atan(1.5);
    const double square = other_pair ? 90.0 * kDeg : 0.0;
    EXPECT_NEAR(yaw_of(box), square, kAngleTolerance) << "a pair of faces flat on the pads";
    EXPECT_NEAR(g.world.opening(), other_pair ? 0.06 : 0.04, 1e-4);
    EXPECT_NEAR(box.translation().x(), g.tcp.translation().x(), kPositionTolerance);
    EXPECT_NEAR(box.translation().y(), 0.0, kAcrossDrift) << "turned about its own vertical axis";
    EXPECT_NEAR(box.linear()(2, 2), 1.0, 1e-12) << "still upright";
  }
}

TEST(CompliantGrasp, BoxNearItsWidestOrientationIsRefused) {
  // 50 deg: within 10 deg of the unstable 56.3 deg, where it could turn either way.
  const Scene s = scene_with(kBox, 50.0 * kDeg);
  Grasped g = close_at(s, V(0.15, 0.0, s.table.height + 0.045));
  EXPECT_EQ(g.world.held(), -1);
  const Failure& f = g.world.first_failure();
  ASSERT_EQ(f.kind, FailureKind::kGraspTurnTooLarge) << describe(f);
  EXPECT_EQ(f.object, 0);
  EXPECT_NEAR(f.depth, 50.0 * kDeg, kAngleTolerance);
  EXPECT_NE(describe(f).find("within 10 deg of its widest orientation between them"), std::string::npos) << describe(f);
  EXPECT_STREQ(failure_kind_name(f.kind), "grasp: turned too far");
  EXPECT_NEAR(yaw_of(g.world.scene().objects[0].pose), 50.0 * kDeg, 1e-12) << "not turned";
}

TEST(CompliantGrasp, PadsLandingOnTopAreRefused) {
  const Scene s = scene_with(kBox);
  const double top = s.table.height + 0.06;
  const double tip_below_tcp = robot::kFingerJointZ + 2.0 * robot::finger_boxes()[0].half_extent.z() - robot::kTcpOffset;
  // The fingertips 2 mm down the box's sides: they close on its top edge.
  {
    Grasped g = close_at(s, V(0.15, 0.0, top + tip_below_tcp - 0.002));
    EXPECT_EQ(g.world.held(), -1);
    ASSERT_EQ(g.world.first_failure().kind, FailureKind::kGraspOnTop) << describe(g.world.first_failure());
    EXPECT_NEAR(g.world.first_failure().depth, 0.002, kPositionTolerance);
  }
  // One finger came down on the box's top (0.5 mm into it: not yet a
  // contact): closing slides it over the top, no grasp.
  {
    Grasped g = close_at(s, V(0.15 - 0.035, 0.0, top + tip_below_tcp - 0.0005));
    EXPECT_EQ(g.world.held(), -1);
    ASSERT_EQ(g.world.first_failure().kind, FailureKind::kGraspOnTop) << describe(g.world.first_failure());
  }
  // Fingertips above the top: nothing between the fingers, nothing happens.
  {
    Grasped g = close_at(s, V(0.15, 0.0, top + tip_below_tcp + 0.002));
    EXPECT_EQ(g.world.held(), -1);
    EXPECT_EQ(g.world.first_failure().kind, FailureKind::kNone) << describe(g.world.first_failure());
    EXPECT_NEAR(g.world.opening(), 0.0, 1e-12);
  }
}

TEST(CompliantGrasp, PushIntoANeighbourIsRefused) {
  // A flat box 3 mm beyond the box's +x face, below the fingertips: the
  // right pad, 1 cm nearer, pushes the box into it.
  Scene s = scene_with(kBox);
  s.objects[1].shape = Shape::box(0.03, 0.05, 0.01);
  s.objects[1].pose = at(0.15 + 0.02 + 0.003 + 0.03, 0.0, s.table.height);
  Grasped g = close_at(s, V(0.16, 0.0, s.table.height + 0.045));
  EXPECT_EQ(g.world.held(), -1);
  const Failure& f = g.world.first_failure();
  ASSERT_EQ(f.kind, FailureKind::kGraspPushedIntoObject) << describe(f);
  EXPECT_EQ(f.object, 0);
  EXPECT_EQ(f.other, 1);
  EXPECT_GT(f.depth, 0.001);
  EXPECT_LE(g.world.scene().objects[0].pose.translation().x(), 0.15 + 0.003 + 0.0015) << "not pushed through it";
}

TEST(CompliantGrasp, PushOffTheTableIsRefused) {
  Scene s = scene_with(kBox);
  s.table.max.x() = 0.158;  // the box's centre 8 mm inside the edge
  Grasped g = close_at(s, V(0.16, 0.0, s.table.height + 0.045));
  EXPECT_EQ(g.world.held(), -1);
  ASSERT_EQ(g.world.first_failure().kind, FailureKind::kGraspPushedOffSupport) << describe(g.world.first_failure());
  EXPECT_LE(g.world.scene().objects[0].pose.translation().x(), 0.158);
}

TEST(CompliantGrasp, LimitsOfTheRuleAreNamedFailures) {
  // Pushed 25 mm: farther than the rule's 20 mm.
  {
    const Scene s = scene_with(Shape::box(0.01, 0.03, 0.06));
    Grasped g = close_at(s, V(0.175, 0.0, s.table.height + 0.045));
    EXPECT_EQ(g.world.held(), -1);
    ASSERT_EQ(g.world.first_failure().kind, FailureKind::kGraspPushTooFar) << describe(g.world.first_failure());
    EXPECT_GT(g.world.first_failure().depth, kMaxPush);
  }
  // A cylinder's axis 15 mm beside the pads' centre line (their half width is 11 mm).
  {
    const Scene s = scene_with(kCylinder);
    Grasped g = close_at(s, V(0.15, 0.015, s.table.height + 0.045));
    EXPECT_EQ(g.world.held(), -1);
    ASSERT_EQ(g.world.first_failure().kind, FailureKind::kGraspBesideThePads) << describe(g.world.first_failure());
  }
}

TEST(CompliantGrasp, TiltedHandCentresWithoutAFingerContact) {
  // The hand turned 8 deg about its x axis (the closing axis 8 deg off the
  // horizontal), TCP 6 mm off: the pads' faces are tilted planes, pushed up
  // to where each is farthest in; no finger goes into the box.
  const Scene s = scene_with(kBox);
  WorldSim w = WorldSim::create(s, robot::kReadyPose, 0.08).value();
  robot::JointVector q = robot::kReadyPose;
  Eigen::Isometry3d tcp = tcp_down(V(0.156, 0.0, s.table.height + 0.045), kAcrossX);
  tcp.linear() = tcp.linear() * Eigen::AngleAxisd(8.0 * kDeg, V::UnitX()).toRotationMatrix();
  Eigen::Isometry3d above = tcp;
  above.translation().z() += 0.1;
  move_to(&w, &q, above, 0.08);
  move_to(&w, &q, tcp, 0.08);
  gripper(&w, q, 0.0, 0.001);
  ASSERT_EQ(w.held(), 0) << describe(w.first_failure());
  EXPECT_EQ(w.first_failure().kind, FailureKind::kNone) << describe(w.first_failure());
  EXPECT_GT(w.opening(), 0.04) << "a tilted pair of pads stops wider than the box";
  // Both pads touch: the box lies between the two tilted planes.
  const Eigen::Isometry3d& box = w.scene().objects[0].pose;
  EXPECT_NEAR(yaw_of(box), 0.0, kAngleTolerance);
}

TEST(CompliantGrasp, AtOneKiloHertzTheFingersNeverGoIntoThePushedObject) {
  // The demo steps the world every millisecond (0.1 mm of closing per step).
  const Scene s = scene_with(kBox, 10.0 * kDeg);
  Grasped g = close_at(s, V(0.162, 0.004, s.table.height + 0.045), kAcrossX, 0.001);
  ASSERT_EQ(g.world.held(), 0) << describe(g.world.first_failure());
  EXPECT_EQ(g.world.first_failure().kind, FailureKind::kNone) << describe(g.world.first_failure());
  EXPECT_EQ(g.world.contact_steps(), 0);
  EXPECT_NEAR(g.world.scene().objects[0].pose.translation().x(), g.tcp.translation().x(), kPositionTolerance);
}

}  // namespace
}  // namespace i2a::world
