#include "safety/robot_geometry.h"

#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/sphere.h>

namespace i2a::safety {

RobotGeometry::RobotGeometry(const robot::ArmModel& arm, double margin) : margin_(margin) {
  if (arm.kinematics == robot::ArmKinematics::kSerialChain) {
    chain_ = true;
    add_chain_spheres(arm.chain);
  } else {
    add_franka_volumes();
  }
}

void RobotGeometry::add_franka_volumes() {
  int i = 0;
  for (const robot::Capsule& c : robot::arm_capsules()) {
    const Eigen::Vector3d axis = c.b - c.a;
    Eigen::Isometry3d local = Eigen::Isometry3d::Identity();
    local.translation() = 0.5 * (c.a + c.b);
    // FCL's capsule lies along its local z.
    local.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), axis.normalized()).toRotationMatrix();
    local_[i] = local;
    bodies_[i] = c.body;
    length_[i] = axis.norm();
    radius_[i] = c.radius + margin_;
    half_[i] = Eigen::Vector3d::Zero();
    objects_[i] = std::make_unique<fcl::CollisionObjectd>(
        std::make_shared<fcl::Capsuled>(c.radius + margin_, axis.norm()), local);
    ++i;
  }
  for (const robot::FingerBox& box : robot::finger_boxes()) {
    Eigen::Isometry3d local = Eigen::Isometry3d::Identity();
    local.translation() = box.center;
    const Eigen::Vector3d size = 2.0 * (box.half_extent + Eigen::Vector3d::Constant(margin_));
    local_[i] = local;
    bodies_[i] = box.body;
    box_[i] = true;
    half_[i] = 0.5 * size;
    objects_[i] = std::make_unique<fcl::CollisionObjectd>(std::make_shared<fcl::Boxd>(size), local);
    ++i;
  }
  count_ = i;
}

void RobotGeometry::add_chain_spheres(const robot::SerialChain& chain) {
  int i = 0;
  for (size_t link = 0; link < static_cast<size_t>(robot::kArmDof); ++link) {
    for (size_t s = 0; s < chain.sphere_count[link] && s < robot::kMaxLinkSpheres; ++s) {
      const robot::LinkSphere& sphere = chain.spheres[link][s];
      Eigen::Isometry3d local = Eigen::Isometry3d::Identity();
      local.translation() = Eigen::Vector3d(sphere.center[0], sphere.center[1], sphere.center[2]);
      local_[i] = local;
      // spheres[link] ride on the link after joint link + 1.
      bodies_[i] = static_cast<robot::Body>(static_cast<int>(robot::Body::kLink1) + static_cast<int>(link));
      length_[i] = 0.0;
      radius_[i] = sphere.radius + margin_;
      half_[i] = Eigen::Vector3d::Zero();
      objects_[i] = std::make_unique<fcl::CollisionObjectd>(std::make_shared<fcl::Sphered>(sphere.radius + margin_), local);
      ++i;
    }
  }
  count_ = i;
}

void RobotGeometry::set_state(const robot::LinkFrames& frames, double gripper_opening) {
  if (chain_) {
    // A chain's links carry its volumes; its hand (and the held object) is link7.
    for (int l = 0; l <= robot::kArmDof; ++l) poses_[l] = frames.link[static_cast<size_t>(l)];
    for (int b = static_cast<int>(robot::Body::kHand); b < robot::kBodyCount; ++b) poses_[b] = frames.hand;
  } else {
    poses_ = robot::body_poses(frames, gripper_opening);
  }
  for (int i = 0; i < count_; ++i) {
    world_[i] = poses_[static_cast<int>(bodies_[i])] * local_[i];
    objects_[i]->setTransform(world_[i]);
    objects_[i]->computeAABB();
  }
}

void RobotGeometry::segment(int i, Eigen::Vector3d* a, Eigen::Vector3d* b, double* radius) const {
  const Eigen::Vector3d half_axis = world_[i].linear().col(2) * (0.5 * length_[i]);
  *a = world_[i].translation() - half_axis;
  *b = world_[i].translation() + half_axis;
  *radius = radius_[i];
}

}  // namespace i2a::safety
