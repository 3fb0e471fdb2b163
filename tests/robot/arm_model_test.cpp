// The arm description (robot/arm_model.h): the Panda and FR3 instances carry
// today's numbers, and a URDF-like serial chain (what a CAN arm's config
// gives) evaluates like the Franka's DH model when it describes the Franka.
#include "robot/arm_model.h"

#include <cmath>

#include <gtest/gtest.h>

#include "common/splitmix64.h"
#include "robot/arm_kinematics.h"
#include "robot/franka_model.h"

namespace i2a::robot {
namespace {

// franka_description's URDF joint origins (franka_arm.xacro), each joint
// about its child's z; the tool: flange 0.107, hand yaw -pi/4, TCP 0.1034.
ArmModel franka_as_chain() {
  ArmModel m = panda_arm();
  m.name = arm_name("panda-as-chain");
  m.kinematics = ArmKinematics::kSerialChain;
  const double h = kPi / 2;
  const std::array<std::array<double, 6>, kArmDof> origins = {{
      {0, 0, 0.333, 0, 0, 0},      {0, 0, 0, -h, 0, 0},      {0, -0.316, 0, h, 0, 0}, {0.0825, 0, 0, h, 0, 0},
      {-0.0825, 0.384, 0, -h, 0, 0}, {0, 0, 0, h, 0, 0},     {0.088, 0, 0, h, 0, 0},
  }};
  for (size_t j = 0; j < origins.size(); ++j) {
    m.chain.joints[j].origin_xyz = {origins[j][0], origins[j][1], origins[j][2]};
    m.chain.joints[j].origin_rpy = {origins[j][3], origins[j][4], origins[j][5]};
    m.chain.joints[j].axis = {0, 0, 1};
  }
  m.chain.tool_xyz = {0, 0, kFlangeD + kTcpOffset};
  m.chain.tool_rpy = {0, 0, kHandYaw};
  return m;
}

JointVector random_q(SplitMix64& rng, const ArmModel& m) {
  JointVector q;
  for (int j = 0; j < kArmDof; ++j) q[j] = m.lower[j] + rng.uniform() * (m.upper[j] - m.lower[j]);
  return q;
}

TEST(ArmModel, FrankaInstancesCarryTheFrankaLimits) {
  for (RobotModel franka : {RobotModel::kPanda, RobotModel::kFr3}) {
    const ArmModel& m = franka_arm(franka);
    const JointLimits& l = joint_limits(franka);
    EXPECT_STREQ(m.name_cstr(), robot_model_name(franka));
    EXPECT_EQ(m.lower, l.lower);
    EXPECT_EQ(m.upper, l.upper);
    EXPECT_EQ(m.max_velocity, l.max_velocity);
    EXPECT_EQ(m.limit_eps, 1e-3);
    EXPECT_EQ(m.max_gripper_opening, kMaxGripperOpening);
    EXPECT_EQ(m.kinematics, ArmKinematics::kFranka);
  }
  EXPECT_EQ(panda_arm().velocity_rule, VelocityRule::kConstant);
  EXPECT_EQ(panda_arm().lost_packet_ticks, 3.0);
  EXPECT_EQ(panda_arm().max_acceleration[1], 7.5);
  EXPECT_EQ(panda_arm().max_jerk[6], 10000.0);
  EXPECT_EQ(fr3_arm().velocity_rule, VelocityRule::kPositionDependent);
  EXPECT_EQ(fr3_arm().lost_packet_ticks, 0.0);
  EXPECT_EQ(fr3_arm().position_velocity[5].lower_stop, 0.54092);
  // Within limits, NaN refused.
  EXPECT_TRUE(within_limits(panda_arm(), kReadyPose));
  JointVector q = kReadyPose;
  q[2] = std::nan("");
  EXPECT_FALSE(within_limits(panda_arm(), q));
}

TEST(ArmModel, NamesAreCutToTheCapacity) {
  const std::string longer(kArmNameCapacity + 10, 'x');
  const auto name = arm_name(longer.c_str());
  EXPECT_EQ(std::string(name.data()).size(), kArmNameCapacity - 1);
}

TEST(ArmKinematics, FrankaModelIsTheDhChainBitForBit) {
  SplitMix64 rng(3);
  for (int i = 0; i < 50; ++i) {
    const JointVector q = random_q(rng, panda_arm());
    const LinkFrames a = arm_forward_kinematics(panda_arm(), q);
    const LinkFrames b = forward_kinematics(q);
    EXPECT_TRUE(a.tcp.matrix() == b.tcp.matrix());
    EXPECT_TRUE(arm_point_jacobian(panda_arm(), a, a.tcp.translation()) == point_jacobian(b, b.tcp.translation()));
  }
}

TEST(ArmKinematics, SerialChainOfTheFrankaUrdfMatchesTheDhModel) {
  const ArmModel chain = franka_as_chain();
  SplitMix64 rng(5);
  for (int i = 0; i < 100; ++i) {
    const JointVector q = random_q(rng, chain);
    const LinkFrames c = arm_forward_kinematics(chain, q);
    const LinkFrames d = forward_kinematics(q);
    EXPECT_LT((c.tcp.matrix() - d.tcp.matrix()).cwiseAbs().maxCoeff(), 1e-12);
    for (int k = 1; k <= kArmDof; ++k) {
      // The URDF's joint frames are the DH frames (both rotate about their own z at the joint).
      EXPECT_LT((c.link[static_cast<size_t>(k)].translation() - d.link[static_cast<size_t>(k)].translation()).norm(), 1e-12) << k;
    }
    const Jacobian jc = arm_point_jacobian(chain, c, c.tcp.translation());
    const Jacobian jd = point_jacobian(d, d.tcp.translation());
    EXPECT_LT((jc - jd).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(ArmKinematics, SerialChainJacobianMatchesFiniteDifferences) {
  // A chain with tilted axes and offsets (a CAN arm's kind).
  ArmModel m = panda_arm();
  m.kinematics = ArmKinematics::kSerialChain;
  SplitMix64 rng(7);
  for (size_t j = 0; j < static_cast<size_t>(kArmDof); ++j) {
    ChainJoint& joint = m.chain.joints[j];
    joint.origin_xyz = {0.1 * rng.uniform() - 0.05, 0.1 * rng.uniform() - 0.05, 0.05 + 0.1 * rng.uniform()};
    joint.origin_rpy = {rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5};
    const Eigen::Vector3d axis = Eigen::Vector3d(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5).normalized();
    joint.axis = {axis.x(), axis.y(), axis.z()};
  }
  m.chain.base_xyz = {0.1, -0.2, 0.3};
  m.chain.base_rpy = {0.1, 0.2, 0.3};
  m.chain.tool_xyz = {0.01, 0.02, 0.1};
  const JointVector q = random_q(rng, m);
  const LinkFrames f = arm_forward_kinematics(m, q);
  const Jacobian jac = arm_point_jacobian(m, f, f.tcp.translation());
  const double h = 1e-6;
  for (int k = 0; k < kArmDof; ++k) {
    JointVector qp = q, qm = q;
    qp[k] += h;
    qm[k] -= h;
    const Eigen::Isometry3d tp = arm_tcp_pose(m, qp), tm = arm_tcp_pose(m, qm);
    const Eigen::Vector3d v = (tp.translation() - tm.translation()) / (2 * h);
    const Eigen::AngleAxisd w(tp.linear() * tm.linear().transpose());
    const Eigen::Vector3d omega = w.axis() * w.angle() / (2 * h);
    EXPECT_LT((v - jac.block<3, 1>(0, k)).norm(), 1e-6) << "joint " << k;
    EXPECT_LT((omega - jac.block<3, 1>(3, k)).norm(), 1e-6) << "joint " << k;
  }
}

}  // namespace
}  // namespace i2a::robot
