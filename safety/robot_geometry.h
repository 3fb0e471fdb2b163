// The robot's collision volumes as FCL objects: franka_description's capsules
// (robot/franka_collision_model.h) and the finger boxes, each grown by the
// check's safety margin (a capsule's radius + margin is exactly its
// Minkowski sum with a ball of that radius; a box grown by the margin on
// every side contains it). Built once; set_state() only moves them.
#pragma once

#include <array>
#include <memory>

#include <fcl/narrowphase/collision_object.h>

#include "robot/franka_collision_model.h"

namespace i2a::safety {

class RobotGeometry {
 public:
  static constexpr int kElementCount = robot::kCapsuleCount + 2;

  explicit RobotGeometry(double margin);

  // Poses every element (scene frame) and updates its bounding box.
  void set_state(const robot::LinkFrames& frames, double gripper_opening);

  // The same volumes as plain geometry (scene frame, margin included), for
  // cheap conservative bounds: a capsule's segment and radius, or a box's
  // pose and half extents.
  bool is_box(int i) const { return i >= robot::kCapsuleCount; }
  void segment(int i, Eigen::Vector3d* a, Eigen::Vector3d* b, double* radius) const;
  const Eigen::Isometry3d& box_pose(int i) const { return world_[i]; }
  const Eigen::Vector3d& box_half_extent(int i) const { return half_[i]; }

  fcl::CollisionObjectd& element(int i) { return *objects_[i]; }
  const fcl::CollisionObjectd& element(int i) const { return *objects_[i]; }
  robot::Body body(int i) const { return bodies_[i]; }
  const robot::BodyPoses& body_poses() const { return poses_; }
  double margin() const { return margin_; }

 private:
  double margin_;
  std::array<std::unique_ptr<fcl::CollisionObjectd>, kElementCount> objects_;
  std::array<Eigen::Isometry3d, kElementCount> local_;  // element in its body frame
  std::array<robot::Body, kElementCount> bodies_;
  std::array<Eigen::Isometry3d, kElementCount> world_;  // element pose, scene frame
  std::array<double, kElementCount> length_{};          // capsule segment length
  std::array<double, kElementCount> radius_{};          // capsule radius + margin
  std::array<Eigen::Vector3d, kElementCount> half_;     // box half extents + margin
  robot::BodyPoses poses_;
};

}  // namespace i2a::safety
