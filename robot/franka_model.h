// The Franka Panda / FR3 arm: Franka's published DH table (Craig / modified
// convention), the flange, hand and TCP offsets, and per-model joint limits.
//
// Sources (see docs/safety.md):
// - DH table, flange and limits of the Panda: Franka's "Robot and interface
//   specifications" page (frankaemika.github.io/docs/control_parameters.html),
//   "Denavit-Hartenberg parameters" and "Limits for Panda".
// - FR3 limits: the same page, "Limits for Franka Research 3".
// - Hand at rpy (0, 0, -pi/4) on the flange, TCP 0.1034 m along the hand's z:
//   franka_ros franka_description/robots/common/franka_hand.xacro
//   (tcp_xyz default '0 0 0.1034') and the panda_arm_hand xacro's hand joint.
// Units: metres, radians. Both models share the kinematics; only limits differ.
#pragma once

#include <array>

#include "robot/arm_model.h"
#include "robot/joint_types.h"

namespace i2a::robot {

// One row of the modified (Craig) DH table: the joint frame i is reached from
// frame i-1 by Rot_x(alpha) * Trans_x(a) * Rot_z(theta_i) * Trans_z(d).
struct DhRow {
  double a;
  double d;
  double alpha;
};

inline constexpr double kPi = 3.14159265358979323846;

inline constexpr std::array<DhRow, kArmDof> kFrankaDh = {{
    {0.0, 0.333, 0.0},
    {0.0, 0.0, -kPi / 2},
    {0.0, 0.316, kPi / 2},
    {0.0825, 0.0, kPi / 2},
    {-0.0825, 0.384, -kPi / 2},
    {0.0, 0.0, kPi / 2},
    {0.088, 0.0, kPi / 2},
}};
inline constexpr double kFlangeD = 0.107;          // link7 -> flange along z
inline constexpr double kHandYaw = -kPi / 4;       // flange -> hand about z
inline constexpr double kTcpOffset = 0.1034;       // hand -> TCP along z
inline constexpr double kFingerJointZ = 0.0584;    // hand -> finger joints along z
inline constexpr double kMaxGripperOpening = 0.08; // both fingers, metres

struct JointLimits {
  JointVector lower;
  JointVector upper;
  JointVector max_velocity;  // rad/s; FR3's are the position-independent maxima
};

const JointLimits& joint_limits(RobotModel model);
const char* robot_model_name(RobotModel model);  // "panda", "fr3"

// True when every q_j lies in [lower_j, upper_j] (and is finite).
bool within_limits(RobotModel model, const JointVector& q);

// The Panda / FR3 as the loop, the planner and the simulator see them
// (robot/arm_model.h): the joint limits above, libfranka's velocity,
// acceleration and jerk limits (see motion/joint_limits.h for the sources),
// the DH kinematics and the hand's opening. Namespace-scope constants: no
// guarded initialisation on the 1 kHz path.
const ArmModel& franka_arm(RobotModel model) noexcept;
inline const ArmModel& panda_arm() noexcept { return franka_arm(RobotModel::kPanda); }
inline const ArmModel& fr3_arm() noexcept { return franka_arm(RobotModel::kFr3); }

// Panda's "ready" pose (libfranka examples' q for move-to-start).
inline constexpr JointVector kReadyPose = {0.0, -kPi / 4, 0.0, -3 * kPi / 4, 0.0, kPi / 2, kPi / 4};

}  // namespace i2a::robot
