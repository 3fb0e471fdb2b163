// Inverse kinematics: round trips, limits respected, continuity, failures.
#include "safety/inverse_kinematics.h"

#include <cmath>

#include <gtest/gtest.h>

#include "common/splitmix64.h"
#include "robot/franka_kinematics.h"
#include "robot/franka_model.h"

namespace i2a::safety {
namespace {

using robot::JointVector;

double max_abs_diff(const JointVector& a, const JointVector& b) {
  double m = 0;
  for (int j = 0; j < robot::kArmDof; ++j) m = std::max(m, std::abs(a[j] - b[j]));
  return m;
}

// Targets near a random configuration, seeded at that configuration: the
// solver reaches them, inside the limits, close to the seed (same branch).
TEST(InverseKinematics, ReachesNearbyPosesOnTheSeedsBranch) {
  SplitMix64 rng(5);
  for (auto model : {robot::RobotModel::kPanda, robot::RobotModel::kFr3}) {
    const robot::JointLimits& l = robot::joint_limits(model);
    for (int trial = 0; trial < 40; ++trial) {
      JointVector seed, goal;
      for (int j = 0; j < robot::kArmDof; ++j) {
        const double span = l.upper[j] - l.lower[j];
        seed[j] = l.lower[j] + (0.15 + 0.7 * rng.uniform()) * span;
        goal[j] = seed[j] + (rng.uniform() - 0.5) * 0.3;
      }
      const Eigen::Isometry3d target = robot::tcp_pose(model, goal);
      const IkResult r = solve_ik(model, target, seed);
      ASSERT_EQ(r.outcome, IkOutcome::kSolved) << "trial " << trial << " pos err " << r.position_error;
      EXPECT_TRUE(robot::within_limits(model, r.q));
      const Eigen::Isometry3d reached = robot::tcp_pose(model, r.q);
      EXPECT_LT((reached.translation() - target.translation()).norm(), 2e-4);
      EXPECT_LT(max_abs_diff(r.q, seed), 1.2) << "trial " << trial;
    }
  }
}

TEST(InverseKinematics, FarAwayPoseIsUnreachable) {
  Eigen::Isometry3d target = robot::tcp_pose(robot::RobotModel::kPanda, robot::kReadyPose);
  target.translation() = Eigen::Vector3d(1.4, 0.0, 0.3);
  const IkResult r = solve_ik(robot::RobotModel::kPanda, target, robot::kReadyPose);
  EXPECT_EQ(r.outcome, IkOutcome::kUnreachable);
  EXPECT_TRUE(robot::within_limits(robot::RobotModel::kPanda, r.q));
}

// The TCP close in front of the shoulder: the elbow would fold past joint
// 4's lower limit, where the iteration stalls.
TEST(InverseKinematics, TooCloseToTheShoulderIsAJointLimit) {
  Eigen::Isometry3d target = robot::tcp_pose(robot::RobotModel::kPanda, robot::kReadyPose);
  target.translation() = Eigen::Vector3d(0.15, 0.0, 0.30);
  const IkResult r = solve_ik(robot::RobotModel::kPanda, target, robot::kReadyPose);
  EXPECT_EQ(r.outcome, IkOutcome::kJointLimit);
  EXPECT_EQ(r.limit_joint, 3);
  EXPECT_TRUE(robot::within_limits(robot::RobotModel::kPanda, r.q));
}

// A straight line of TCP poses solved one after the other: no joint jumps.
TEST(InverseKinematics, ConsecutivePosesGiveContinuousJoints) {
  JointVector q = robot::kReadyPose;
  Eigen::Isometry3d target = robot::tcp_pose(robot::RobotModel::kPanda, q);
  for (int i = 0; i < 30; ++i) {
    target.translation() += Eigen::Vector3d(0.01, 0.008, -0.006);
    const IkResult r = solve_ik(robot::RobotModel::kPanda, target, q);
    ASSERT_EQ(r.outcome, IkOutcome::kSolved) << i;
    EXPECT_LT(max_abs_diff(r.q, q), 0.15) << i;
    q = r.q;
  }
}

}  // namespace
}  // namespace i2a::safety
