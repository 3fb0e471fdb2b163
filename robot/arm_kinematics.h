// Forward kinematics and Jacobians of any ArmModel (robot/arm_model.h): the
// Franka's DH chain (robot/franka_kinematics.h) or a URDF-like serial chain.
//
// Frames as in robot/franka_kinematics.h: link[0] the base, link[i] the
// frame after joint i; for a serial chain flange = hand = link[7] and tcp =
// flange * the chain's tool transform, and link[0] = base * the chain's
// own base placement. Pure functions on fixed-size types: no allocation,
// usable from the 1 kHz loop.
#pragma once

#include <array>

#include <Eigen/Geometry>

#include "robot/arm_model.h"
#include "robot/franka_kinematics.h"

namespace i2a::robot {

// URDF <origin xyz rpy>: Trans(xyz) * Rz(yaw) * Ry(pitch) * Rx(roll).
Eigen::Isometry3d urdf_origin(const std::array<double, 3>& xyz, const std::array<double, 3>& rpy);

LinkFrames chain_forward_kinematics(const SerialChain& chain, const JointVector& q,
                                    const Eigen::Isometry3d& base = Eigen::Isometry3d::Identity());

LinkFrames arm_forward_kinematics(const ArmModel& model, const JointVector& q,
                                  const Eigen::Isometry3d& base = Eigen::Isometry3d::Identity());

// TCP pose in the arm's base frame (what RobotState::O_T_EE carries).
Eigen::Isometry3d arm_tcp_pose(const ArmModel& model, const JointVector& q);

// The Jacobian of `point` (fixed to the last link; joints past `joints` do
// not move it) at the pose `frames`: each joint's axis as the model defines
// it (the Franka's z, a chain joint's `axis`).
Jacobian arm_point_jacobian(const ArmModel& model, const LinkFrames& frames, const Eigen::Vector3d& point,
                            int joints = kArmDof);

}  // namespace i2a::robot
