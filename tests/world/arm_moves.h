// Moving the simulated arm in the world's rule tests: poses, IK, straight
// moves stepped through the world, the gripper stepped until it stops.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <optional>

#include "robot/franka_model.h"
#include "world/inverse_kinematics.h"
#include "world/world_sim.h"

namespace i2a::world::testing {

using V = Eigen::Vector3d;

inline Eigen::Isometry3d at(double x, double y, double z, double yaw = 0.0) {
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.linear() = Eigen::AngleAxisd(yaw, V::UnitZ()).toRotationMatrix();
  p.translation() = V(x, y, z);
  return p;
}

// A top-down TCP pose: the hand's y (the closing axis) along (sin yaw, -cos yaw).
inline Eigen::Isometry3d tcp_down(const V& p, double yaw) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear().col(0) = V(std::cos(yaw), std::sin(yaw), 0.0);
  t.linear().col(1) = V(std::sin(yaw), -std::cos(yaw), 0.0);
  t.linear().col(2) = V(0.0, 0.0, -1.0);
  t.translation() = p;
  return t;
}

inline robot::JointVector reach(const Eigen::Isometry3d& tcp, const robot::JointVector& seed = robot::kReadyPose) {
  const std::optional<robot::JointVector> q = solve_ik(robot::RobotModel::kPanda, robot_base_pose().inverse() * tcp, seed, robot::kReadyPose);
  EXPECT_TRUE(q.has_value()) << "IK failed for " << tcp.translation().transpose();
  return q.value_or(robot::kReadyPose);
}

inline void move_to(WorldSim* w, robot::JointVector* q, const Eigen::Isometry3d& target, double opening, int steps = 40) {
  const Eigen::Isometry3d start = w->tcp();
  for (int i = 1; i <= steps; ++i) {
    const double s = static_cast<double>(i) / steps;
    Eigen::Isometry3d p = target;
    p.translation() = (1 - s) * start.translation() + s * target.translation();
    p.linear() = Eigen::Quaterniond(start.linear()).slerp(s, Eigen::Quaterniond(target.linear())).toRotationMatrix();
    *q = reach(p, *q);
    w->step(*q, opening, 0.02);
  }
}

inline void gripper(WorldSim* w, const robot::JointVector& q, double opening, double dt = 0.02) {
  const int steps = static_cast<int>(std::ceil(2.0 / dt));
  for (int i = 0; i < steps; ++i) w->step(q, opening, dt);
}

}  // namespace i2a::world::testing
