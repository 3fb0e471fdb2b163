// Forward kinematics, Jacobian and limits of the Franka model.
#include "robot/franka_kinematics.h"

#include <cmath>

#include <gtest/gtest.h>

#include "common/splitmix64.h"
#include "robot/franka_model.h"

namespace i2a::robot {
namespace {

JointVector random_q(SplitMix64& rng, RobotModel model = RobotModel::kPanda) {
  const JointLimits& l = joint_limits(model);
  JointVector q;
  for (int j = 0; j < kArmDof; ++j) q[j] = l.lower[j] + rng.uniform() * (l.upper[j] - l.lower[j]);
  return q;
}

Eigen::Isometry3d rpy_xyz(double r, double p, double y, double x0, double y0, double z0) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(x0, y0, z0);
  t.linear() = (Eigen::AngleAxisd(y, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(p, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(r, Eigen::Vector3d::UnitX())).toRotationMatrix();
  return t;
}

// An independent computation: franka_description's URDF joint origins
// (franka_arm.xacro: xyz / rpy per joint, rotation about the child's z),
// the hand joint rpy (0, 0, -pi/4) and the TCP 0.1034 m along the hand's z.
Eigen::Isometry3d urdf_tcp(const JointVector& q, Eigen::Isometry3d* link7 = nullptr) {
  const double h = kPi / 2;
  const Eigen::Isometry3d origins[7] = {
      rpy_xyz(0, 0, 0, 0, 0, 0.333),       rpy_xyz(-h, 0, 0, 0, 0, 0),
      rpy_xyz(h, 0, 0, 0, -0.316, 0),      rpy_xyz(h, 0, 0, 0.0825, 0, 0),
      rpy_xyz(-h, 0, 0, -0.0825, 0.384, 0), rpy_xyz(h, 0, 0, 0, 0, 0),
      rpy_xyz(h, 0, 0, 0.088, 0, 0)};
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  for (int j = 0; j < 7; ++j) t = t * origins[j] * Eigen::AngleAxisd(q[j], Eigen::Vector3d::UnitZ());
  if (link7 != nullptr) *link7 = t;
  t = t * rpy_xyz(0, 0, 0, 0, 0, 0.107) * rpy_xyz(0, 0, -kPi / 4, 0, 0, 0) *
      rpy_xyz(0, 0, 0, 0, 0, 0.1034);
  return t;
}

TEST(FrankaKinematics, ReadyPoseGivesTheKnownTcp) {
  const Eigen::Isometry3d tcp = tcp_pose(RobotModel::kPanda, kReadyPose);
  // libfranka's O_T_EE at the ready pose with the Franka Hand: x 0.307,
  // y 0, z 0.487, gripper pointing straight down.
  EXPECT_NEAR(tcp.translation().x(), 0.3069, 5e-4);
  EXPECT_NEAR(tcp.translation().y(), 0.0, 1e-12);
  EXPECT_NEAR(tcp.translation().z(), 0.4869, 5e-4);
  const Eigen::Matrix3d expected = Eigen::Vector3d(1, -1, -1).asDiagonal();
  EXPECT_LT((tcp.linear() - expected).norm(), 1e-9) << tcp.linear();
}

TEST(FrankaKinematics, MatchesAnIndependentUrdfChain) {
  SplitMix64 rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    const JointVector q = random_q(rng);
    Eigen::Isometry3d link7;
    const Eigen::Isometry3d expected = urdf_tcp(q, &link7);
    const LinkFrames f = forward_kinematics(q);
    EXPECT_LT((f.tcp.matrix() - expected.matrix()).norm(), 1e-12) << "trial " << trial;
    EXPECT_LT((f.link[7].matrix() - link7.matrix()).norm(), 1e-12) << "trial " << trial;
  }
}

TEST(FrankaKinematics, BaseTransformComposes) {
  Eigen::Isometry3d base = Eigen::Isometry3d::Identity();
  base.translation() = Eigen::Vector3d(-0.3, 0.0, 0.752);
  base.rotate(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()));
  const LinkFrames f = forward_kinematics(kReadyPose, base);
  const Eigen::Isometry3d expected = base * tcp_pose(RobotModel::kPanda, kReadyPose);
  EXPECT_LT((f.tcp.matrix() - expected.matrix()).norm(), 1e-12);
  EXPECT_NEAR(f.link[1].translation().z(), 0.752 + 0.333, 1e-12);
}

// Finite differences of the TCP pose: linear part from positions, angular
// part from the rotation vector of R(q + h e_j) R(q - h e_j)^T / 2h.
TEST(FrankaKinematics, JacobianMatchesFiniteDifferences) {
  SplitMix64 rng(11);
  const double h = 1e-6;
  for (int trial = 0; trial < 50; ++trial) {
    const JointVector q = random_q(rng);
    const Jacobian j = tcp_jacobian(q);
    for (int c = 0; c < kArmDof; ++c) {
      JointVector qp = q, qm = q;
      qp[c] += h;
      qm[c] -= h;
      const Eigen::Isometry3d tp = tcp_pose(RobotModel::kPanda, qp);
      const Eigen::Isometry3d tm = tcp_pose(RobotModel::kPanda, qm);
      const Eigen::Vector3d v = (tp.translation() - tm.translation()) / (2 * h);
      const Eigen::AngleAxisd d(tp.linear() * tm.linear().transpose());
      const Eigen::Vector3d w = d.axis() * d.angle() / (2 * h);
      EXPECT_LT((j.block<3, 1>(0, c) - v).norm(), 1e-6) << "trial " << trial << " joint " << c;
      EXPECT_LT((j.block<3, 1>(3, c) - w).norm(), 1e-6) << "trial " << trial << " joint " << c;
    }
  }
}

TEST(FrankaKinematics, PointJacobianIgnoresDistalJoints) {
  const LinkFrames f = forward_kinematics(kReadyPose);
  const Jacobian j = point_jacobian(f, f.link[4].translation(), 3);
  for (int c = 3; c < kArmDof; ++c) EXPECT_EQ(j.col(c).norm(), 0.0);
  EXPECT_GT(j.col(0).norm(), 0.0);
}

TEST(FrankaModel, LimitsPerModel) {
  const JointLimits& panda = joint_limits(RobotModel::kPanda);
  EXPECT_EQ(panda.upper[3], -0.0698);
  EXPECT_EQ(panda.lower[3], -3.0718);
  EXPECT_EQ(panda.upper[5], 3.7525);
  EXPECT_EQ(panda.lower[5], -0.0175);
  const JointLimits& fr3 = joint_limits(RobotModel::kFr3);
  EXPECT_EQ(fr3.upper[0], 2.7437);
  EXPECT_EQ(fr3.lower[5], 0.5445);
  EXPECT_EQ(fr3.upper[5], 4.5169);
  EXPECT_TRUE(within_limits(RobotModel::kPanda, kReadyPose));
  EXPECT_TRUE(within_limits(RobotModel::kFr3, kReadyPose));
  JointVector q = kReadyPose;
  q[5] = 0.2;  // inside the Panda's range, below the FR3's lower limit
  EXPECT_TRUE(within_limits(RobotModel::kPanda, q));
  EXPECT_FALSE(within_limits(RobotModel::kFr3, q));
  q[5] = std::nan("");
  EXPECT_FALSE(within_limits(RobotModel::kPanda, q));
  EXPECT_STREQ(robot_model_name(RobotModel::kFr3), "fr3");
}

}  // namespace
}  // namespace i2a::robot
