#include "robot/franka_model.h"

#include <cmath>

namespace i2a::robot {
namespace {

// Panda: libfranka 0.9 / Franka docs "Limits for Panda".
constexpr JointLimits kPandaLimits = {
    {-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973},
    {2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973},
    {2.1750, 2.1750, 2.1750, 2.1750, 2.6100, 2.6100, 2.6100},
};

// FR3: Franka docs "Limits for Franka Research 3" (joint space, q_min/q_max
// and the largest of the position-dependent velocity limits).
constexpr JointLimits kFr3Limits = {
    {-2.7437, -1.7837, -2.9007, -3.0421, -2.8065, 0.5445, -3.0159},
    {2.7437, 1.7837, 2.9007, -0.1518, 2.8065, 4.5169, 3.0159},
    {2.62, 2.62, 2.62, 2.62, 5.26, 4.18, 5.26},
};

// libfranka's motion generator limits (rate_limiting.h), see
// motion/joint_limits.h: Panda 0.9.2, FR3 0.13.
constexpr double kLibfrankaLimitEps = 1e-3;  // kLimitEps
constexpr JointVector kPandaNominalVelocity = {2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61};
constexpr JointVector kPandaAcceleration = {15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0};
constexpr JointVector kPandaJerk = {7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0};
// A Panda velocity this many ticks at full acceleration below the nominal
// maximum still leaves room for 3 lost packets (libfranka 0.9.2).
constexpr double kPandaLostPackets = 3.0;

constexpr std::array<PositionVelocityRule, kArmDof> kFr3Velocity = {{
    {2.62, 0.30, 12.0, 2.75010, -2.75010},
    {2.62, 0.20, 5.17, 1.79180, -1.79180},
    {2.62, 0.20, 7.00, 2.90650, -2.90650},
    {2.62, 0.30, 8.00, -0.14580, -3.04810},
    {5.26, 0.35, 34.0, 2.81010, -2.81010},
    {4.18, 0.35, 11.0, 4.52050, 0.54092},
    {5.26, 0.35, 34.0, 3.01960, -3.01960},
}};
constexpr JointVector kFr3Acceleration = {10, 10, 10, 10, 10, 10, 10};
constexpr JointVector kFr3Jerk = {5000, 5000, 5000, 5000, 5000, 5000, 5000};

constexpr ArmModel make_panda() {
  ArmModel m{};
  m.name = arm_name("panda");
  m.lower = kPandaLimits.lower;
  m.upper = kPandaLimits.upper;
  m.velocity_rule = VelocityRule::kConstant;
  m.max_velocity = kPandaNominalVelocity;
  m.max_acceleration = kPandaAcceleration;
  m.max_jerk = kPandaJerk;
  m.limit_eps = kLibfrankaLimitEps;
  m.lost_packet_ticks = kPandaLostPackets;
  m.max_gripper_opening = kMaxGripperOpening;
  m.kinematics = ArmKinematics::kFranka;
  return m;
}

constexpr ArmModel make_fr3() {
  ArmModel m{};
  m.name = arm_name("fr3");
  m.lower = kFr3Limits.lower;
  m.upper = kFr3Limits.upper;
  m.velocity_rule = VelocityRule::kPositionDependent;
  m.max_velocity = kFr3Limits.max_velocity;
  m.position_velocity = kFr3Velocity;
  m.max_acceleration = kFr3Acceleration;
  m.max_jerk = kFr3Jerk;
  // libfranka 0.13 subtracts kLimitEps (no lost-packet margin) after clamping.
  m.limit_eps = kLibfrankaLimitEps;
  m.lost_packet_ticks = 0.0;
  m.max_gripper_opening = kMaxGripperOpening;
  m.kinematics = ArmKinematics::kFranka;
  return m;
}

constexpr ArmModel kPandaArm = make_panda();
constexpr ArmModel kFr3Arm = make_fr3();

}  // namespace

const JointLimits& joint_limits(RobotModel model) {
  return model == RobotModel::kFr3 ? kFr3Limits : kPandaLimits;
}

const char* robot_model_name(RobotModel model) {
  return model == RobotModel::kFr3 ? "fr3" : "panda";
}

bool within_limits(RobotModel model, const JointVector& q) {
  return within_limits(franka_arm(model), q);
}

const ArmModel& franka_arm(RobotModel model) noexcept {
  return model == RobotModel::kFr3 ? kFr3Arm : kPandaArm;
}

}  // namespace i2a::robot
