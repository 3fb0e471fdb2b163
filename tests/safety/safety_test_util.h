// Synthetic scenes and chunks for the collision-check tests: the RLBench
// layout (base at (-0.30, 0, 0.752), table top at z 0.75), sampled box
// surfaces, TCP poses pointing straight down.
#pragma once

#include <cmath>
#include <vector>

#include <Eigen/Geometry>

#include "robot/franka_kinematics.h"
#include "robot/franka_model.h"
#include "safety/chunk_check.h"
#include "safety/scene.h"

namespace i2a::safety::testing {

inline constexpr double kTableZ = 0.75;

// Surface points of an axis-aligned box, `step` apart.
inline void add_box(std::vector<Eigen::Vector3d>* cloud, const Eigen::Vector3d& center, const Eigen::Vector3d& size,
                    double step = 0.0025) {
  const Eigen::Vector3d h = size / 2;
  for (int axis = 0; axis < 3; ++axis) {
    const int a = (axis + 1) % 3, b = (axis + 2) % 3;
    for (int side = 0; side < 2; ++side) {
      for (double u = -h[a]; u <= h[a] + 1e-12; u += step) {
        for (double v = -h[b]; v <= h[b] + 1e-12; v += step) {
          Eigen::Vector3d p;
          p[axis] = side ? h[axis] : -h[axis];
          p[a] = u;
          p[b] = v;
          cloud->push_back(center + p);
        }
      }
    }
  }
}

// A table-top grid (removed by the scene as the table plane).
inline void add_table(std::vector<Eigen::Vector3d>* cloud) {
  for (double x = -0.2; x <= 0.7; x += 0.02) {
    for (double y = -0.5; y <= 0.5; y += 0.02) cloud->push_back(Eigen::Vector3d(x, y, kTableZ));
  }
}

inline SceneOptions test_scene_options() {
  SceneOptions o;
  o.table_z = kTableZ;
  return o;
}

// The TCP pointing straight down (hand x along scene x), yaw about z.
inline ChunkPose down_pose(double x, double y, double z, double openness = 1.0, double yaw = 0.0) {
  const Eigen::Quaterniond q = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                               Eigen::Quaterniond(Eigen::AngleAxisd(robot::kPi, Eigen::Vector3d::UnitX()));
  ChunkPose p;
  p.position = Eigen::Vector3d(x, y, z);
  p.quaternion_xyzw = Eigen::Vector4d(q.x(), q.y(), q.z(), q.w());
  p.openness = openness;
  return p;
}

// `count` poses on the straight line from `a` to `b` (both included).
inline std::vector<ChunkPose> line_chunk(const ChunkPose& a, const ChunkPose& b, int count) {
  std::vector<ChunkPose> out;
  for (int i = 0; i < count; ++i) {
    const double u = count == 1 ? 1.0 : static_cast<double>(i) / (count - 1);
    ChunkPose p = b;
    p.position = a.position + u * (b.position - a.position);
    out.push_back(p);
  }
  return out;
}

inline motion::PathStart at_rest(const robot::JointVector& q) {
  motion::PathStart s;
  s.q = q;
  return s;
}

// TCP position of q in the RLBench scene frame.
inline Eigen::Vector3d scene_tcp(const robot::JointVector& q) {
  return (rlbench_default_base() * robot::forward_kinematics(q).tcp).translation();
}

}  // namespace i2a::safety::testing
