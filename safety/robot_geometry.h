// The robot's collision volumes as FCL objects, each grown by the check's
// safety margin (a capsule's or a sphere's radius + margin is exactly its
// Minkowski sum with a ball of that radius; a box grown by the margin on
// every side contains it):
// - the Franka: franka_description's capsules (robot/franka_collision_model.h)
//   and the finger boxes;
// - a serial chain (a CAN arm, robot/arm_model.h): its spheres per link, as
//   FCL spheres, at most robot::kMaxLinkSpheres per link.
// Built once; set_state() only moves them (no allocation).
#pragma once

#include <array>
#include <memory>

#include <fcl/narrowphase/collision_object.h>

#include "robot/arm_model.h"
#include "robot/franka_collision_model.h"

namespace i2a::safety {

class RobotGeometry {
 public:
  static constexpr int kFrankaElementCount = robot::kCapsuleCount + 2;
  static constexpr int kMaxElementCount = robot::kArmDof * static_cast<int>(robot::kMaxLinkSpheres);
  static_assert(kMaxElementCount >= kFrankaElementCount);

  RobotGeometry(const robot::ArmModel& arm, double margin);

  int element_count() const { return count_; }

  // Poses every element (scene frame) and updates its bounding box.
  void set_state(const robot::LinkFrames& frames, double gripper_opening);

  // The same volumes as plain geometry (scene frame, margin included), for
  // cheap conservative bounds: a capsule's segment and radius (a sphere is
  // a segment of length 0), or a box's pose and half extents.
  bool is_box(int i) const { return box_[i]; }
  void segment(int i, Eigen::Vector3d* a, Eigen::Vector3d* b, double* radius) const;
  const Eigen::Isometry3d& box_pose(int i) const { return world_[i]; }
  const Eigen::Vector3d& box_half_extent(int i) const { return half_[i]; }

  fcl::CollisionObjectd& element(int i) { return *objects_[i]; }
  const fcl::CollisionObjectd& element(int i) const { return *objects_[i]; }
  robot::Body body(int i) const { return bodies_[i]; }
  const robot::BodyPoses& body_poses() const { return poses_; }
  double margin() const { return margin_; }

 private:
  void add_franka_volumes();
  void add_chain_spheres(const robot::SerialChain& chain);

  double margin_;
  bool chain_ = false;
  int count_ = 0;
  std::array<std::unique_ptr<fcl::CollisionObjectd>, kMaxElementCount> objects_;
  std::array<Eigen::Isometry3d, kMaxElementCount> local_;  // element in its body frame
  std::array<robot::Body, kMaxElementCount> bodies_{};
  std::array<bool, kMaxElementCount> box_{};
  std::array<Eigen::Isometry3d, kMaxElementCount> world_;  // element pose, scene frame
  std::array<double, kMaxElementCount> length_{};          // capsule segment length (0: a sphere)
  std::array<double, kMaxElementCount> radius_{};          // capsule / sphere radius + margin
  std::array<Eigen::Vector3d, kMaxElementCount> half_;     // box half extents + margin
  robot::BodyPoses poses_;
};

}  // namespace i2a::safety
