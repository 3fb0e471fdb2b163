// Forward kinematics and the geometric Jacobian of the Franka arm.
//
// Frames (modified DH, robot/franka_model.h): link[0] is link0 (the base),
// link[i] (i = 1..7) is the frame of joint i, which rotates about its own z.
// flange = link7 * Trans_z(0.107); hand = flange * Rot_z(-pi/4);
// tcp = hand * Trans_z(0.1034). Everything is expressed in the frame `base`
// is given in (identity: the robot's base frame). Pure functions on fixed-size
// types: no allocation, usable from the 1 kHz loop.
#pragma once

#include <array>

#include <Eigen/Geometry>

#include "robot/joint_types.h"

namespace i2a::robot {

struct LinkFrames {
  std::array<Eigen::Isometry3d, kArmDof + 1> link;
  Eigen::Isometry3d flange;
  Eigen::Isometry3d hand;
  Eigen::Isometry3d tcp;
};

// The transform of one modified-DH row at joint angle theta.
Eigen::Isometry3d dh_transform(double a, double d, double alpha, double theta);

LinkFrames forward_kinematics(const JointVector& q,
                              const Eigen::Isometry3d& base = Eigen::Isometry3d::Identity());

// TCP pose in the base frame. The Panda and the FR3 share the kinematics; the
// model is taken so that callers state which robot they mean.
Eigen::Isometry3d tcp_pose(RobotModel model, const JointVector& q);

// Rows 0..2: linear velocity of `point` (a point fixed to the last link that
// moves with joints 1..`joints`), rows 3..5: angular velocity, per unit joint
// velocity. Columns past `joints` are zero (the point does not move with them).
using Jacobian = Eigen::Matrix<double, 6, kArmDof>;
Jacobian point_jacobian(const LinkFrames& frames, const Eigen::Vector3d& point,
                        int joints = kArmDof);

// Geometric Jacobian of the TCP in the base frame.
Jacobian tcp_jacobian(const JointVector& q);

}  // namespace i2a::robot
