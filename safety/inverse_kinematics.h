// Inverse kinematics of an arm's TCP (robot/arm_model.h: the Franka's DH
// chain or a CAN arm's serial chain): damped least squares on the TCP's
// position + orientation Jacobian (robot::arm_point_jacobian) with a
// null-space term, seeded by the previous state.
//
// Elbow continuity: the target is approached along the straight line / slerp
// from the seed's own TCP pose in sub-targets no farther apart than
// `max_substep_m` / `max_substep_rad`, each solved from the last solution, so
// the solution stays on the seed's branch (no elbow or wrist flip between two
// neighbouring chunk poses). Every iterate is clamped into the joint limits,
// so a solution always respects them. A pose that cannot be reached is a
// result, not an error: kUnreachable, or kJointLimit when the iteration stalls
// with a joint held at its limit (the pose would need that joint past it).
// No allocation: fixed-size Eigen types only.
#pragma once

#include <Eigen/Geometry>

#include "robot/arm_model.h"
#include "robot/joint_types.h"

namespace i2a::safety {

struct IkOptions {
  int max_iterations = 300;          // per sub-target
  double position_tolerance = 1e-4;  // metres
  double orientation_tolerance = 1e-3;  // radians
  double damping = 0.01;
  double max_step_rad = 0.15;        // largest joint change per iteration
  double null_space_gain = 0.2;      // pull towards the seed in the null space
  double max_substep_m = 0.05;
  double max_substep_rad = 0.25;
};

enum class IkOutcome : uint8_t { kSolved, kUnreachable, kJointLimit };

struct IkResult {
  IkOutcome outcome = IkOutcome::kUnreachable;
  robot::JointVector q{};
  int limit_joint = -1;            // 0-based, for kJointLimit
  double position_error = 0.0;     // metres, at the returned q
  double orientation_error = 0.0;  // radians
};

// `target` is the TCP pose in the robot's base frame (the frame the arm's
// forward kinematics is given in). Deterministic: the same inputs give the
// same bits.
IkResult solve_ik(const robot::ArmModel& arm, const Eigen::Isometry3d& target, const robot::JointVector& seed,
                  const IkOptions& options = {});

// The Panda / FR3 (robot::franka_arm(model)).
IkResult solve_ik(robot::RobotModel model, const Eigen::Isometry3d& target, const robot::JointVector& seed,
                  const IkOptions& options = {});

}  // namespace i2a::safety
