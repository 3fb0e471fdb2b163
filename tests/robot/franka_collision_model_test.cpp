// Collision volumes of the Franka model and the lever-arm bound.
#include "robot/franka_collision_model.h"

#include <cmath>

#include <gtest/gtest.h>

#include "common/splitmix64.h"
#include "robot/franka_model.h"

namespace i2a::robot {
namespace {

TEST(FrankaCollisionModel, CapsulesFollowFrankaDescription) {
  const auto& capsules = arm_capsules();
  // link1: r 0.06, cylinder length 0.283 centred at z -0.1915.
  const Capsule& link1 = capsules[1];
  EXPECT_EQ(link1.body, Body::kLink1);
  EXPECT_DOUBLE_EQ(link1.radius, 0.06);
  EXPECT_NEAR((link1.b - link1.a).norm(), 0.283, 1e-12);
  EXPECT_NEAR(0.5 * (link1.a + link1.b).z(), -0.1915, 1e-12);
  int per_body[kBodyCount] = {};
  for (const Capsule& c : capsules) ++per_body[static_cast<int>(c.body)];
  EXPECT_EQ(per_body[static_cast<int>(Body::kLink5)], 2);
  EXPECT_EQ(per_body[static_cast<int>(Body::kLink7)], 2);
  EXPECT_EQ(per_body[static_cast<int>(Body::kHand)], 2);
  EXPECT_STREQ(body_name(Body::kRightFinger), "right_finger");
}

TEST(FrankaCollisionModel, FingersOpenSymmetricallyAboutTheTcpAxis) {
  const LinkFrames f = forward_kinematics(kReadyPose);
  const BodyPoses poses = body_poses(f, 0.06);
  const Eigen::Vector3d left = f.hand.inverse() * poses[static_cast<int>(Body::kLeftFinger)].translation();
  const Eigen::Vector3d right = f.hand.inverse() * poses[static_cast<int>(Body::kRightFinger)].translation();
  EXPECT_NEAR(left.y(), 0.03, 1e-12);
  EXPECT_NEAR(right.y(), -0.03, 1e-12);
  EXPECT_NEAR(left.z(), 0.0584, 1e-12);
  // Openings beyond the hand's stroke are clamped.
  const BodyPoses wide = body_poses(f, 1.0);
  EXPECT_NEAR((f.hand.inverse() * wide[static_cast<int>(Body::kLeftFinger)].translation()).y(), 0.04, 1e-12);
}

TEST(FrankaCollisionModel, AdjacentLinksAreAllowedOthersNot) {
  EXPECT_TRUE(self_collision_allowed(Body::kLink1, Body::kLink2));
  EXPECT_TRUE(self_collision_allowed(Body::kLink3, Body::kLink2));
  EXPECT_TRUE(self_collision_allowed(Body::kHand, Body::kLeftFinger));
  EXPECT_TRUE(self_collision_allowed(Body::kLink7, Body::kHand));
  EXPECT_TRUE(self_collision_allowed(Body::kLink1, Body::kLink3));  // SRDF "Never"
  EXPECT_TRUE(self_collision_allowed(Body::kLink6, Body::kLink2));
  EXPECT_FALSE(self_collision_allowed(Body::kLink0, Body::kHand));
  EXPECT_FALSE(self_collision_allowed(Body::kLink2, Body::kLeftFinger));
  EXPECT_FALSE(self_collision_allowed(Body::kLink1, Body::kLink5));
  EXPECT_FALSE(self_collision_allowed(Body::kLink7, Body::kLink2));
  // Symmetric.
  for (int i = 0; i < kBodyCount; ++i) {
    for (int j = 0; j < kBodyCount; ++j) {
      EXPECT_EQ(self_collision_allowed(static_cast<Body>(i), static_cast<Body>(j)),
                self_collision_allowed(static_cast<Body>(j), static_cast<Body>(i)));
    }
  }
}

// The lever-arm bound must hold for every point of every body: move each
// joint a little from random configurations and compare the displacement of
// capsule ends (grown by their radius) and finger corners with the bound.
TEST(FrankaCollisionModel, LeverArmBoundsEveryBodyPointsMotion) {
  SplitMix64 rng(3);
  const JointLimits& l = joint_limits(RobotModel::kPanda);
  for (int trial = 0; trial < 200; ++trial) {
    JointVector q, dq;
    for (int j = 0; j < kArmDof; ++j) {
      q[j] = l.lower[j] + rng.uniform() * (l.upper[j] - l.lower[j]);
      dq[j] = (rng.uniform() - 0.5) * 1e-4;
    }
    JointVector q2 = q;
    for (int j = 0; j < kArmDof; ++j) q2[j] += dq[j];
    const double opening = rng.uniform() * kMaxGripperOpening;
    const BodyPoses a = body_poses(forward_kinematics(q), opening);
    const BodyPoses b = body_poses(forward_kinematics(q2), opening);
    for (int body = 0; body < kBodyCount; ++body) {
      double bound = 0.0;
      for (int j = 1; j <= kArmDof; ++j) bound += lever_arm(static_cast<Body>(body), j, 0.0) * std::abs(dq[j - 1]);
      for (const Capsule& c : arm_capsules()) {
        if (static_cast<int>(c.body) != body) continue;
        for (const Eigen::Vector3d& p : {c.a, c.b}) {
          // A point on the capsule surface: the end pushed out by the radius.
          for (int axis = 0; axis < 3; ++axis) {
            const Eigen::Vector3d s = p + c.radius * Eigen::Vector3d::Unit(axis);
            const double moved = (b[body] * s - a[body] * s).norm();
            EXPECT_LE(moved, bound * (1 + 1e-9) + 1e-15) << body_name(c.body) << " trial " << trial;
          }
        }
      }
    }
  }
  EXPECT_EQ(lever_arm(Body::kLink0, 1, 0.0), 0.0);
  EXPECT_EQ(lever_arm(Body::kLink3, 4, 0.0), 0.0);
  EXPECT_GT(lever_arm(Body::kHand, 1, 0.0), 0.8);
  EXPECT_NEAR(lever_arm(Body::kHand, 1, 0.01) - lever_arm(Body::kHand, 1, 0.0), 0.01, 1e-12);
}

}  // namespace
}  // namespace i2a::robot
