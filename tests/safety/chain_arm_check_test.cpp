// The collision check of a CAN arm (a serial chain with spheres per link,
// robot/arm_model.h) on OpenArm's config (fixtures/can/openarm_v10.conf):
// a chunk that passes, a link driven into a box (refused, the link named),
// an unreachable keypose, self-collision, the lever arms bounding every
// sphere point's motion, the scene's robot filter on the chain's spheres,
// a scene built for another arm refused, and the IK on the chain reaching
// seeded in-range poses from perturbed seeds.
//
// The arm stands on a 1 cm plate on the table: its base at (0, 0, 0.76) in
// the scene frame, the table plane at 0.75. At q = 0 OpenArm's chain points
// along the base's +y; the chunks below move between raised-elbow states.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/splitmix64.h"
#include "robot/arm_kinematics.h"
#include "safety/arm_bodies.h"
#include "safety/chunk_check.h"
#include "safety/inverse_kinematics.h"
#include "targets/can/arm_config.h"
#include "targets/can/can_arm_model.h"
#include "tests/safety/safety_test_util.h"
#include "tests/test_paths.h"

namespace i2a::safety {
namespace {

using robot::JointVector;
using robot::kArmDof;

robot::ArmModel openarm() {
  const std::string path = i2a::testing::source_dir() + "/fixtures/can/openarm_v10.conf";
  Result<can::ArmConfig> config = can::read_arm_config(path);
  EXPECT_TRUE(config.is_ok()) << config.status().message();
  Result<robot::ArmModel> model = can::arm_model_from_config(config.value());
  EXPECT_TRUE(model.is_ok()) << model.status().message();
  return model.value();
}

SceneOptions openarm_scene_options(const robot::ArmModel& arm) {
  SceneOptions o = testing::test_scene_options();
  o.arm = arm;
  o.base = base_from_xyz_yaw(0.0, 0.0, 0.76, 0.0);
  return o;
}

constexpr JointVector kStart = {0.0, -0.6, 0.0, 1.2, 0.0, 0.0, 0.0};
constexpr JointVector kEnd = {1.0, -0.9, 0.3, 1.6, 0.3, 0.3, 0.4};

JointVector lerp(const JointVector& a, const JointVector& b, double u) {
  JointVector q;
  for (int j = 0; j < kArmDof; ++j) q[j] = a[j] + (b[j] - a[j]) * u;
  return q;
}

ChunkPose pose_of(const robot::ArmModel& arm, const Eigen::Isometry3d& base, const JointVector& q, double openness = 1.0) {
  const Eigen::Isometry3d t = base * robot::arm_forward_kinematics(arm, q).tcp;
  const Eigen::Quaterniond r(t.linear());
  ChunkPose p;
  p.position = t.translation();
  p.quaternion_xyzw = Eigen::Vector4d(r.x(), r.y(), r.z(), r.w());
  p.openness = openness;
  return p;
}

// The TCP poses of a straight joint-space move from a to b, `count` of them (b last).
std::vector<ChunkPose> joint_space_chunk(const robot::ArmModel& arm, const Eigen::Isometry3d& base, const JointVector& a,
                                         const JointVector& b, int count) {
  std::vector<ChunkPose> chunk;
  for (int i = 1; i <= count; ++i) chunk.push_back(pose_of(arm, base, lerp(a, b, static_cast<double>(i) / count)));
  return chunk;
}

// Scene + checker; the scene on the heap (the checker keeps a pointer to it).
struct Checked {
  std::unique_ptr<Scene> scene;
  std::unique_ptr<ChunkChecker> checker;
};

Checked make(const robot::ArmModel& arm, const std::vector<Eigen::Vector3d>& cloud, double margin = 0.01,
             const JointVector& q0 = kStart, bool table = true) {
  SceneOptions so = openarm_scene_options(arm);
  so.table = table;
  Result<Scene> scene = Scene::build(cloud, q0, 0.0, so);
  EXPECT_TRUE(scene.is_ok()) << scene.status().message();
  Checked c;
  c.scene = std::make_unique<Scene>(std::move(scene.value()));
  CheckOptions o;
  o.model = arm;
  o.margin = margin;
  Result<ChunkChecker> checker = ChunkChecker::create(*c.scene, o);
  EXPECT_TRUE(checker.is_ok()) << checker.status().message();
  c.checker = std::make_unique<ChunkChecker>(std::move(checker.value()));
  return c;
}

std::vector<Eigen::Vector3d> table_only() {
  std::vector<Eigen::Vector3d> c;
  testing::add_table(&c);
  return c;
}

// Where link `link`'s first sphere centre is at q, scene frame.
Eigen::Vector3d sphere_centre(const robot::ArmModel& arm, const Eigen::Isometry3d& base, const JointVector& q, int link,
                              size_t sphere = 0) {
  const robot::LinkFrames f = robot::arm_forward_kinematics(arm, q, base);
  const std::array<double, 3>& c = arm.chain.spheres[static_cast<size_t>(link - 1)][sphere].center;
  return f.link[static_cast<size_t>(link)] * Eigen::Vector3d(c[0], c[1], c[2]);
}

TEST(ChainArmCheck, OpenArmChunkIsAcceptedAndEndsAtItsLastPose) {
  const robot::ArmModel arm = openarm();
  Checked c = make(arm, table_only());
  const Eigen::Isometry3d base = c.scene->options().base;
  const std::vector<ChunkPose> chunk = joint_space_chunk(arm, base, kStart, kEnd, 6);
  const CheckResult r = c.checker->check(testing::at_rest(kStart), 0.0, chunk);
  ASSERT_TRUE(r.verdict.accepted) << verdict_summary(r.verdict);
  EXPECT_GT(r.verdict.states_checked, 6);
  EXPECT_EQ(r.ik_count, 6);
  ASSERT_GT(r.path.waypoint_count(), 0);
  const JointVector end = r.path.position(r.path.length());
  const Eigen::Isometry3d tcp = base * robot::arm_forward_kinematics(arm, end).tcp;
  EXPECT_LT((tcp.translation() - chunk.back().position).norm(), 2e-4);
  for (int j = 0; j < kArmDof; ++j) {
    EXPECT_GE(end[j], arm.lower[j]);
    EXPECT_LE(end[j], arm.upper[j]);
  }
  // The same chunk against the Panda's geometry is another check: a scene
  // built for the Panda is refused by a check of the CAN arm.
  const Scene panda_scene = Scene::build(table_only(), robot::kReadyPose, 0.08, testing::test_scene_options()).value();
  CheckOptions o;
  o.model = arm;
  const Result<ChunkChecker> mismatched = ChunkChecker::create(panda_scene, o);
  ASSERT_FALSE(mismatched.is_ok());
  EXPECT_NE(mismatched.status().message().find("openarm-v10-right"), std::string::npos) << mismatched.status().message();
  EXPECT_NE(mismatched.status().message().find("panda"), std::string::npos) << mismatched.status().message();
  // A chain without spheres has nothing to check: refused, not accepted.
  robot::ArmModel bare = arm;
  bare.chain.sphere_count.fill(0);
  SceneOptions bare_options = openarm_scene_options(bare);
  const Scene bare_scene = Scene::build(table_only(), kStart, 0.0, bare_options).value();
  o.model = bare;
  const Result<ChunkChecker> no_volumes = ChunkChecker::create(bare_scene, o);
  ASSERT_FALSE(no_volumes.is_ok());
  EXPECT_NE(no_volumes.status().message().find("no collision spheres"), std::string::npos) << no_volumes.status().message();
}

TEST(ChainArmCheck, LinkDrivenIntoABoxIsRefusedWithTheLinkNamed) {
  const robot::ArmModel arm = openarm();
  const Eigen::Isometry3d base = openarm_scene_options(arm).base;
  // A 4 cm box where link4's sphere (the elbow) passes half-way through the move.
  const Eigen::Vector3d box = sphere_centre(arm, base, lerp(kStart, kEnd, 0.5), 4);
  ASSERT_GT((box - sphere_centre(arm, base, kStart, 4)).norm(), 0.1);  // clear at the start
  std::vector<Eigen::Vector3d> cloud = table_only();
  testing::add_box(&cloud, box, Eigen::Vector3d(0.04, 0.04, 0.04));
  Checked c = make(arm, cloud);
  const CheckResult r = c.checker->check(testing::at_rest(kStart), 0.0, joint_space_chunk(arm, base, kStart, kEnd, 6));
  ASSERT_FALSE(r.verdict.accepted);
  EXPECT_EQ(r.verdict.reason, Reason::kCollision) << verdict_summary(r.verdict);
  EXPECT_EQ(r.verdict.obstacle_kind, ObstacleKind::kPoint);
  EXPECT_STREQ(r.verdict.obstacle, "scene");
  EXPECT_GT(r.verdict.s, 0.0);
  ASSERT_EQ(std::string(r.verdict.body).rfind("link", 0), 0u) << r.verdict.body;
  // The named link is the one at the contact: one of its spheres (grown by
  // the margin) reaches the contact point at the failing state.
  const int link = r.verdict.body[4] - '0';
  ASSERT_GE(link, 1);
  ASSERT_LE(link, kArmDof);
  const JointVector q = r.path.position(r.verdict.s);
  double nearest = 1e9;
  for (size_t k = 0; k < arm.chain.sphere_count[static_cast<size_t>(link - 1)]; ++k) {
    const double radius = arm.chain.spheres[static_cast<size_t>(link - 1)][k].radius;
    nearest = std::min(nearest, (sphere_centre(arm, base, q, link, k) - r.verdict.where).norm() - radius - 0.01);
  }
  EXPECT_LE(nearest, 0.005) << r.verdict.body << " at " << r.verdict.where.transpose();
  EXPECT_NE(verdict_summary(r.verdict).find(r.verdict.body), std::string::npos);
  std::printf("box in the elbow's way: %s\n", verdict_summary(r.verdict).c_str());
}

TEST(ChainArmCheck, UnreachableKeyposeIsRefusedWithANamedError) {
  const robot::ArmModel arm = openarm();
  Checked c = make(arm, table_only());
  const Eigen::Isometry3d base = c.scene->options().base;
  // 1.5 m from the base: OpenArm's chain is 0.64 m long.
  ChunkPose far = pose_of(arm, base, kEnd);
  far.position = base * Eigen::Vector3d(0.0, 1.5, 0.3);
  const std::vector<ChunkPose> chunk = {pose_of(arm, base, lerp(kStart, kEnd, 0.5)), far};
  const CheckResult r = c.checker->check(testing::at_rest(kStart), 0.0, chunk);
  ASSERT_FALSE(r.verdict.accepted);
  EXPECT_TRUE(r.verdict.reason == Reason::kUnreachable || r.verdict.reason == Reason::kJointLimit)
      << verdict_summary(r.verdict);
  EXPECT_EQ(r.verdict.chunk_index, 1);
  EXPECT_STREQ(r.verdict.body, "tcp");
  EXPECT_NE(verdict_summary(r.verdict).find(reason_name(r.verdict.reason)), std::string::npos);
  EXPECT_EQ(r.path.waypoint_count(), 0);  // nothing built, nothing to move along
  std::printf("1.5 m from the base: %s\n", verdict_summary(r.verdict).c_str());

  // The IK alone: unreachable as a result, never a pose outside the ranges.
  Eigen::Isometry3d target = robot::arm_tcp_pose(arm, kEnd);
  target.translation() = Eigen::Vector3d(0.0, 1.5, 0.3);  // base frame
  const IkResult ik = solve_ik(arm, target, kStart);
  EXPECT_NE(ik.outcome, IkOutcome::kSolved);
  EXPECT_TRUE(robot::within_limits(arm, ik.q));
  EXPECT_GT(ik.position_error, 0.5);
}

// OpenArm's config cannot fold the forearm onto the upper arm: at joint 4's
// stop (2.4 rad) link5's sphere stays 2.27 cm from link3's (a sampled
// minimum over 4000 random in-range states: 2.27 cm), so a 1 cm margin on
// both keeps them apart and the fold is refused only with a margin above
// 1.14 cm. What the config can reach is the wrist folded back onto the
// shoulder: link6 against link1.
TEST(ChainArmCheck, SelfCollisionIsRefusedWithBothLinksNamed) {
  const robot::ArmModel arm = openarm();
  const Eigen::Isometry3d base = openarm_scene_options(arm).base;
  {
    SCOPED_TRACE("wrist onto the shoulder");
    // The arm reaches below its base here: no table (the arm on a wall mount).
    const JointVector folded = {-2.88, -3.29, -1.42, 2.38, 0.28, -0.57, -0.06};
    Checked c = make(arm, {Eigen::Vector3d(3.0, 3.0, 3.0)}, 0.01, folded, false);
    JointVector near = folded;
    near[3] = 1.9;  // seeded next to the fold, so the IK lands on it
    near[1] = -3.0;
    const CheckResult r = c.checker->check(testing::at_rest(near), 0.0, std::vector<ChunkPose>{pose_of(arm, base, folded)});
    ASSERT_FALSE(r.verdict.accepted);
    EXPECT_EQ(r.verdict.reason, Reason::kSelfCollision) << verdict_summary(r.verdict);
    EXPECT_EQ(r.verdict.obstacle_kind, ObstacleKind::kBody);
    const std::string pair = std::string(r.verdict.body) + "/" + r.verdict.obstacle;
    EXPECT_TRUE(pair == "link1/link6" || pair == "link1/link7") << pair;
  }
  {
    SCOPED_TRACE("forearm onto the upper arm at joint 4's stop");
    JointVector fold = {0.0, -0.6, 0.0, 2.4, 0.0, 0.0, 0.0};
    for (const double margin : {0.01, 0.015}) {
      Checked c = make(arm, table_only(), margin);
      const CheckResult r = c.checker->check(testing::at_rest(kStart), 0.0, joint_space_chunk(arm, base, kStart, fold, 4));
      if (margin == 0.01) {
        EXPECT_TRUE(r.verdict.accepted) << verdict_summary(r.verdict);
      } else {
        ASSERT_FALSE(r.verdict.accepted);
        EXPECT_EQ(r.verdict.reason, Reason::kSelfCollision) << verdict_summary(r.verdict);
        EXPECT_STREQ(r.verdict.body, "link3");
        EXPECT_STREQ(r.verdict.obstacle, "link5");
      }
    }
  }
}

// Every point of a link's spheres grown by the margin moves at most
// sum_j lever[link][j] * |dq_j|: the densification's bound on the chain.
TEST(ChainArmCheck, LeverArmsBoundEverySpherePointsMotion) {
  const robot::ArmModel arm = openarm();
  const double margin = 0.01;
  const ArmBodies bodies = arm_bodies(arm, margin);
  SplitMix64 rng(12);
  for (int trial = 0; trial < 300; ++trial) {
    JointVector q, q2, dq;
    for (int j = 0; j < kArmDof; ++j) {
      q[j] = arm.lower[j] + rng.uniform() * (arm.upper[j] - arm.lower[j]);
      dq[j] = (rng.uniform() - 0.5) * 1e-4;
      q2[j] = q[j] + dq[j];
    }
    const robot::LinkFrames a = robot::arm_forward_kinematics(arm, q), b = robot::arm_forward_kinematics(arm, q2);
    for (int link = 1; link <= kArmDof; ++link) {
      double bound = 0.0;
      for (int j = 0; j < kArmDof; ++j) bound += bodies.lever[static_cast<size_t>(link)][static_cast<size_t>(j)] * std::abs(dq[j]);
      const size_t i = static_cast<size_t>(link - 1);
      for (size_t k = 0; k < arm.chain.sphere_count[i]; ++k) {
        const robot::LinkSphere& s = arm.chain.spheres[i][k];
        for (int axis = 0; axis < 6; ++axis) {
          const Eigen::Vector3d p = Eigen::Vector3d(s.center[0], s.center[1], s.center[2]) +
                                    (axis < 3 ? 1.0 : -1.0) * (s.radius + margin) * Eigen::Vector3d::Unit(axis % 3);
          const double moved = (b.link[static_cast<size_t>(link)] * p - a.link[static_cast<size_t>(link)] * p).norm();
          EXPECT_LE(moved, bound * (1 + 1e-9) + 1e-15) << "link" << link << " trial " << trial;
        }
      }
      // A joint past the link does not move it.
      for (int j = link; j < kArmDof; ++j) EXPECT_EQ(bodies.lever[static_cast<size_t>(link)][static_cast<size_t>(j)], 0.0);
    }
  }
  // Neighbours and the wrist pair may touch; link1 / link6 may not.
  using robot::Body;
  EXPECT_TRUE(bodies.self_collision_allowed[static_cast<int>(Body::kLink3)][static_cast<int>(Body::kLink4)]);
  EXPECT_TRUE(bodies.self_collision_allowed[static_cast<int>(Body::kLink5)][static_cast<int>(Body::kLink7)]);
  EXPECT_FALSE(bodies.self_collision_allowed[static_cast<int>(Body::kLink1)][static_cast<int>(Body::kLink6)]);
  EXPECT_FALSE(bodies.self_collision_allowed[static_cast<int>(Body::kLink3)][static_cast<int>(Body::kLink5)]);
  EXPECT_FALSE(bodies.present[static_cast<int>(Body::kHand)]);
}

// The scene takes the chain's own points out (its spheres at q0, grown by
// the robot filter's margin), and only those.
TEST(ChainArmCheck, SceneFiltersTheChainsOwnPoints) {
  const robot::ArmModel arm = openarm();
  const SceneOptions o = openarm_scene_options(arm);
  std::vector<Eigen::Vector3d> cloud;
  for (int link = 1; link <= kArmDof; ++link) {
    const Eigen::Vector3d c = sphere_centre(arm, o.base, kStart, link);
    const double r = arm.chain.spheres[static_cast<size_t>(link - 1)][0].radius;
    for (int axis = 0; axis < 3; ++axis) cloud.push_back(c + r * Eigen::Vector3d::Unit(axis));
  }
  const Eigen::Vector3d box = o.base * Eigen::Vector3d(0.3, -0.3, 0.2);  // away from the arm
  testing::add_box(&cloud, box, Eigen::Vector3d(0.04, 0.04, 0.04));
  const Scene scene = Scene::build(cloud, kStart, 0.0, o).value();
  EXPECT_EQ(scene.stats().robot, 21u);
  EXPECT_EQ(scene.stats().obstacle, cloud.size() - 21u);
}

// IK on the chain: forward kinematics of random in-range states gives the
// target poses; solved from a seed perturbed by 0.1 rad (normal) per joint,
// the solution's TCP is within the stated tolerance (1e-4 m, 1e-3 rad).
TEST(ChainArmIk, ReachesSeededPosesWithinTolerance) {
  const robot::ArmModel arm = openarm();
  const IkOptions options;
  SplitMix64 rng(2026);
  int solved = 0, trials = 200;
  double worst_position = 0.0, worst_orientation = 0.0;
  for (int trial = 0; trial < trials; ++trial) {
    JointVector q, seed;
    for (int j = 0; j < kArmDof; ++j) {
      // Away from the stops, so the pose does not need a joint past one.
      const double lo = arm.lower[j] + 0.1, hi = arm.upper[j] - 0.1;
      q[j] = lo + rng.uniform() * (hi - lo);
      seed[j] = std::clamp(q[j] + 0.1 * rng.normal(), arm.lower[j], arm.upper[j]);
    }
    const Eigen::Isometry3d target = robot::arm_tcp_pose(arm, q);
    const IkResult r = solve_ik(arm, target, seed, options);
    ASSERT_TRUE(robot::within_limits(arm, r.q)) << "trial " << trial;
    if (r.outcome != IkOutcome::kSolved) continue;
    ++solved;
    // The reported error, checked independently.
    const Eigen::Isometry3d reached = robot::arm_tcp_pose(arm, r.q);
    const double position = (reached.translation() - target.translation()).norm();
    const double orientation = Eigen::AngleAxisd(reached.linear().transpose() * target.linear()).angle();
    EXPECT_LE(position, options.position_tolerance) << "trial " << trial;
    EXPECT_LE(orientation, options.orientation_tolerance) << "trial " << trial;
    worst_position = std::max(worst_position, position);
    worst_orientation = std::max(worst_orientation, orientation);
    // Deterministic: the same inputs, the same bits.
    const IkResult again = solve_ik(arm, target, seed, options);
    EXPECT_EQ(again.q, r.q);
  }
  std::printf("chain IK: %d of %d solved, worst position %.3g m, orientation %.3g rad\n", solved, trials,
              worst_position, worst_orientation);
  EXPECT_GE(solved, trials * 98 / 100);
}

}  // namespace
}  // namespace i2a::safety
