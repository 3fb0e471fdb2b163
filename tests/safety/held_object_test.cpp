// The held object: found between the closed fingers (or given), carried
// with the hand, checked against the scene, never an obstacle itself, and
// allowed to touch the destination at the end of a placing chunk.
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

}  // namespace
}  // namespace i2a::safety
