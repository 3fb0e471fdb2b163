// A small damped-least-squares inverse kinematics for the expert's keyposes
// (the world's own: the collision check's solver in safety/ is another
// engineer's and was not there to build on). TCP pose in the robot's base
// frame; iterations of dq = J^T (J J^T + lambda^2 I)^-1 e on the geometric
// Jacobian, with a null-space pull towards `rest` so that chained solutions
// stay in one arm configuration, joints clamped to their limits (2 mrad
// inside). Deterministic; no allocation (fixed-size Eigen).
#pragma once

#include <optional>

#include <Eigen/Geometry>

#include "robot/joint_types.h"

namespace i2a::world {

struct IkOptions {
  int max_iterations = 300;
  double damping = 0.03;
  double position_tolerance = 1e-4;  // metres
  double angle_tolerance = 1e-3;     // radians
  double max_step = 0.15;            // radians per iteration (largest joint)
  double rest_gain = 0.05;
};

std::optional<robot::JointVector> solve_ik(robot::RobotModel model, const Eigen::Isometry3d& tcp_in_base, const robot::JointVector& seed,
                                           const robot::JointVector& rest, const IkOptions& options = {});

}  // namespace i2a::world
