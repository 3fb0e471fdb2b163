// The held object: found between the closed fingers (or given), carried
// with the hand, checked against the scene, never an obstacle itself, and
// allowed to touch the destination at the end of a placing chunk.
#include <algorithm>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "safety/chunk_check.h"
#include "safety/inverse_kinematics.h"
#include "tests/safety/safety_test_util.h"

namespace i2a::safety {
namespace {

using namespace i2a::safety::testing;
using robot::JointVector;

constexpr double kOpening = 0.04;  // the fingers closed on a 4 cm wide object

JointVector grasp_state() {
  const ChunkPose p = down_pose(0.35, 0.0, 0.95);
  Eigen::Isometry3d target = Eigen::Isometry3d::Identity();
  target.linear() = Eigen::Quaterniond(p.quaternion_xyzw[3], p.quaternion_xyzw[0], p.quaternion_xyzw[1],
                                       p.quaternion_xyzw[2]).toRotationMatrix();
  target.translation() = p.position;
  const IkResult r = solve_ik(robot::RobotModel::kPanda, rlbench_default_base().inverse() * target, robot::kReadyPose);
  EXPECT_EQ(r.outcome, IkOutcome::kSolved);
  return r.q;
}

// A 3 x 4 x 10 cm object held with its top 2 cm above the TCP (bottom 8 cm below).
std::vector<Eigen::Vector3d> held_object_points() {
  std::vector<Eigen::Vector3d> c;
  add_box(&c, Eigen::Vector3d(0.35, 0.0, 0.92), Eigen::Vector3d(0.03, 0.04, 0.10));
  return c;
}

struct HeldSetup {
  std::unique_ptr<Scene> scene;
  std::unique_ptr<ChunkChecker> checker;
};

HeldSetup setup(std::vector<Eigen::Vector3d> cloud, HeldObjectSource source) {
  const std::vector<Eigen::Vector3d> object = held_object_points();
  cloud.insert(cloud.end(), object.begin(), object.end());
  add_table(&cloud);
  SceneOptions o = test_scene_options();
  o.held = source;
  Result<Scene> scene = Scene::build(cloud, grasp_state(), kOpening, o,
                                     source == HeldObjectSource::kGiven ? std::span<const Eigen::Vector3d>(object)
                                                                        : std::span<const Eigen::Vector3d>());
  EXPECT_TRUE(scene.is_ok()) << scene.status().message();
  HeldSetup s;
  s.scene = std::make_unique<Scene>(std::move(scene.value()));
  s.checker = std::make_unique<ChunkChecker>(std::move(ChunkChecker::create(*s.scene, CheckOptions{}).value()));
  return s;
}

std::vector<ChunkPose> lift_and_move(double final_openness = 0.0) {
  std::vector<ChunkPose> c = line_chunk(down_pose(0.35, 0.0, 0.97, 0.0), down_pose(0.35, 0.0, 1.05, 0.0), 3);
  c.push_back(down_pose(0.25, 0.15, 1.05, final_openness));
  return c;
}

TEST(HeldObject, FoundBetweenTheFingersCarriedAndNotAnObstacle) {
  HeldSetup s = setup({}, HeldObjectSource::kBetweenFingers);
  ASSERT_TRUE(s.scene->has_held_object());
  EXPECT_GT(s.scene->stats().held, 500u);
  const CheckResult r = s.checker->check(at_rest(grasp_state()), kOpening, lift_and_move());
  EXPECT_TRUE(r.verdict.accepted) << verdict_summary(r.verdict);
  // Lowering the hand 3 cm: the object goes down with it. Without the
  // held-object logic its points are an obstacle below the fingers.
  const std::vector<ChunkPose> lower = {down_pose(0.35, 0.0, 0.935, 0.0), down_pose(0.35, 0.0, 0.92, 0.0)};
  EXPECT_TRUE(s.checker->check(at_rest(grasp_state()), kOpening, lower).verdict.accepted);
  HeldSetup plain = setup({}, HeldObjectSource::kNone);
  EXPECT_FALSE(plain.scene->has_held_object());
  const CheckResult blocked = plain.checker->check(at_rest(grasp_state()), kOpening, lower);
  ASSERT_FALSE(blocked.verdict.accepted);
  EXPECT_EQ(blocked.verdict.reason, Reason::kCollision) << verdict_summary(blocked.verdict);
  EXPECT_EQ(blocked.verdict.obstacle_kind, ObstacleKind::kPoint);
}

TEST(HeldObject, GivenMaskWorksLikeTheFingerSearch) {
  HeldSetup s = setup({}, HeldObjectSource::kGiven);
  ASSERT_TRUE(s.scene->has_held_object());
  const CheckResult r = s.checker->check(at_rest(grasp_state()), kOpening, lift_and_move());
  EXPECT_TRUE(r.verdict.accepted) << verdict_summary(r.verdict);
}

// An obstacle the fingers clear but the object hanging below them does not.
TEST(HeldObject, CarriedObjectHitsWhatTheHandClears) {
  std::vector<Eigen::Vector3d> cloud;
  add_box(&cloud, Eigen::Vector3d(0.35, 0.2, 0.825), Eigen::Vector3d(0.1, 0.1, 0.15));  // top at 0.90
  HeldSetup s = setup(cloud, HeldObjectSource::kBetweenFingers);
  const std::vector<ChunkPose> chunk = {down_pose(0.35, 0.0, 0.96, 0.0), down_pose(0.35, 0.2, 0.96, 0.0),
                                        down_pose(0.35, 0.35, 0.96, 0.0)};
  const CheckResult r = s.checker->check(at_rest(grasp_state()), kOpening, chunk);
  ASSERT_FALSE(r.verdict.accepted);
  EXPECT_EQ(r.verdict.reason, Reason::kCollision) << verdict_summary(r.verdict);
  EXPECT_STREQ(r.verdict.body, "held_object");
  EXPECT_EQ(r.verdict.obstacle_kind, ObstacleKind::kPoint);
  // The empty hand passes above the same box.
  std::vector<Eigen::Vector3d> box_only;
  add_box(&box_only, Eigen::Vector3d(0.35, 0.2, 0.825), Eigen::Vector3d(0.1, 0.1, 0.15));
  add_table(&box_only);
  const Scene empty_hand = Scene::build(box_only, grasp_state(), kOpening, test_scene_options()).value();
  ChunkChecker c = ChunkChecker::create(empty_hand, CheckOptions{}).value();
  EXPECT_TRUE(c.check(at_rest(grasp_state()), kOpening, chunk).verdict.accepted);
}

// Placing: the object is lowered onto a box top and released. Contact at the
// end is the task (accepted); the same motion without the release is not a
// placing chunk (rejected).
TEST(HeldObject, PlacingContactAtTheEndIsAllowed) {
  std::vector<Eigen::Vector3d> cloud;
  add_box(&cloud, Eigen::Vector3d(0.35, 0.25, 0.805), Eigen::Vector3d(0.1, 0.1, 0.11));  // top at 0.86
  HeldSetup s = setup(cloud, HeldObjectSource::kBetweenFingers);
  std::vector<ChunkPose> chunk = {down_pose(0.35, 0.0, 1.0, 0.0), down_pose(0.35, 0.25, 1.0, 0.0),
                                  down_pose(0.35, 0.25, 0.96, 0.0), down_pose(0.35, 0.25, 0.94, 1.0)};
  const CheckResult placed = s.checker->check(at_rest(grasp_state()), kOpening, chunk);
  EXPECT_TRUE(placed.verdict.accepted) << verdict_summary(placed.verdict);
  chunk.back().openness = 0.0;
  const CheckResult pressed = s.checker->check(at_rest(grasp_state()), kOpening, chunk);
  ASSERT_FALSE(pressed.verdict.accepted);
  EXPECT_EQ(pressed.verdict.reason, Reason::kCollision) << verdict_summary(pressed.verdict);
  EXPECT_STREQ(pressed.verdict.body, "held_object");
  // Pushing the object 5 cm into the destination is beyond the tolerance.
  chunk.back() = down_pose(0.35, 0.25, 0.89, 1.0);
  const CheckResult deep = s.checker->check(at_rest(grasp_state()), kOpening, chunk);
  EXPECT_FALSE(deep.verdict.accepted);
}

// Placing on the table itself: lowering the object until its bottom meets
// the table plane and releasing it there is the task (accepted); keeping the
// gripper closed makes the same contact a collision with the plane.
TEST(HeldObject, PlacingOnTheTableIsAllowedNearThePlacePose) {
  HeldSetup s = setup({}, HeldObjectSource::kBetweenFingers);
  // The object's bottom is 8 cm below the TCP: the last pose sets it 2 mm
  // into the table's plane.
  const double tcp_z = kTableZ + 0.08 - 0.002;
  std::vector<ChunkPose> chunk = {down_pose(0.35, 0.0, 1.0, 0.0), down_pose(0.35, 0.2, 1.0, 0.0),
                                  down_pose(0.35, 0.2, tcp_z + 0.02, 0.0), down_pose(0.35, 0.2, tcp_z, 1.0)};
  const CheckResult placed = s.checker->check(at_rest(grasp_state()), kOpening, chunk);
  EXPECT_TRUE(placed.verdict.accepted) << verdict_summary(placed.verdict);
  chunk.back().openness = 0.0;
  const CheckResult pressed = s.checker->check(at_rest(grasp_state()), kOpening, chunk);
  ASSERT_FALSE(pressed.verdict.accepted);
  EXPECT_STREQ(pressed.verdict.body, "held_object") << verdict_summary(pressed.verdict);
}

// The hand's second capsule (franka_description's volume for the open
// fingers' sweep) intersects a held object by construction. The held object
// is an allowed pair with the wrist, the hand and the fingers (the world
// leaves that capsule out for it, docs/world.md) and is checked against
// links 0-5 only. A given object (the goal stage's mask) keeps its points
// inside the capsule, and carrying it is accepted; the object found between
// the fingers grows only through points outside the arm's volumes, so its
// part inside the capsule is the hand's (checked against the scene with it).
TEST(HeldObject, TheHandsFingerSweepCapsuleHoldsTheObjectAndIsAnAllowedPair) {
  const robot::Capsule* sweep = nullptr;
  for (const robot::Capsule& c : robot::arm_capsules()) {
    if (c.body == robot::Body::kHand && c.a.z() > 0.08) sweep = &c;
  }
  ASSERT_NE(sweep, nullptr);
  auto inside_sweep = [&](const Scene& scene) {
    int inside = 0;
    for (const Eigen::Vector3d& p : scene.held_points_in_hand()) {
      const Eigen::Vector3d ab = sweep->b - sweep->a;
      const double t = std::clamp((p - sweep->a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
      if ((p - (sweep->a + t * ab)).norm() < sweep->radius) ++inside;
    }
    return inside;
  };
  HeldSetup given = setup({}, HeldObjectSource::kGiven);
  ASSERT_TRUE(given.scene->has_held_object());
  EXPECT_GT(inside_sweep(*given.scene), 50) << "held points inside the hand's finger-sweep capsule";
  const CheckResult carried = given.checker->check(at_rest(grasp_state()), kOpening, lift_and_move());
  EXPECT_TRUE(carried.verdict.accepted) << verdict_summary(carried.verdict);
  HeldSetup found = setup({}, HeldObjectSource::kBetweenFingers);
  ASSERT_TRUE(found.scene->has_held_object());
  EXPECT_EQ(inside_sweep(*found.scene), 0);
  for (int b = 0; b < robot::kBodyCount; ++b) {
    const auto body = static_cast<robot::Body>(b);
    EXPECT_EQ(robot::held_object_contact_allowed(body), body >= robot::Body::kLink6) << robot::body_name(body);
  }
}

// check_path: the same placing rule on a given path with the gripper's
// events: opening at the last waypoint while holding is a placing path.
TEST(HeldObject, PlacingThroughCheckPathFollowsTheEvents) {
  std::vector<Eigen::Vector3d> cloud;
  add_box(&cloud, Eigen::Vector3d(0.35, 0.25, 0.805), Eigen::Vector3d(0.1, 0.1, 0.11));  // top at 0.86
  HeldSetup s = setup(cloud, HeldObjectSource::kBetweenFingers);
  const std::vector<ChunkPose> chunk = {down_pose(0.35, 0.0, 1.0, 0.0), down_pose(0.35, 0.25, 1.0, 0.0),
                                        down_pose(0.35, 0.25, 0.96, 0.0), down_pose(0.35, 0.25, 0.94, 1.0)};
  const CheckResult placed = s.checker->check(at_rest(grasp_state()), kOpening, chunk);
  ASSERT_TRUE(placed.verdict.accepted) << verdict_summary(placed.verdict);
  const int last = placed.path.waypoint_count() - 1;
  const GripperEvent open_at_end{last, GripperEvent::Kind::kOpen, robot::kMaxGripperOpening};
  const Verdict v = s.checker->check_path(placed.path, PathGripper{kOpening, std::span<const GripperEvent>(&open_at_end, 1)});
  EXPECT_TRUE(v.accepted) << verdict_summary(v);
  EXPECT_EQ(v.states_checked, placed.verdict.states_checked);
  // Closing instead (or no event) is not placing: the contact is a collision.
  const GripperEvent close_at_end{last, GripperEvent::Kind::kClose, 0.0};
  const Verdict pressed =
      s.checker->check_path(placed.path, PathGripper{kOpening, std::span<const GripperEvent>(&close_at_end, 1)});
  ASSERT_FALSE(pressed.accepted);
  EXPECT_STREQ(pressed.body, "held_object");
  EXPECT_EQ(pressed.chunk_index, last);
  EXPECT_FALSE(s.checker->check_path(placed.path, PathGripper{kOpening, {}}).accepted);
  // Opening early (at the first waypoint) releases the object there: the
  // rest is an empty hand, which clears the box.
  const GripperEvent open_early{0, GripperEvent::Kind::kOpen, robot::kMaxGripperOpening};
  const Verdict released =
      s.checker->check_path(placed.path, PathGripper{kOpening, std::span<const GripperEvent>(&open_early, 1)});
  EXPECT_TRUE(released.accepted) << verdict_summary(released);
}

}  // namespace
}  // namespace i2a::safety
