#include "safety/robot_geometry.h"

#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>

namespace i2a::safety {

RobotGeometry::RobotGeometry(double margin) : margin_(margin) {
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
    radius_[i] = c.radius + margin;
    half_[i] = Eigen::Vector3d::Zero();
    objects_[i] = std::make_unique<fcl::CollisionObjectd>(
        std::make_shared<fcl::Capsuled>(c.radius + margin, axis.norm()), local);
    ++i;
  }
  for (const robot::FingerBox& box : robot::finger_boxes()) {
    Eigen::Isometry3d local = Eigen::Isometry3d::Identity();
    local.translation() = box.center;
    const Eigen::Vector3d size = 2.0 * (box.half_extent + Eigen::Vector3d::Constant(margin));
    local_[i] = local;
    bodies_[i] = box.body;
    half_[i] = 0.5 * size;
    objects_[i] = std::make_unique<fcl::CollisionObjectd>(std::make_shared<fcl::Boxd>(size), local);
    ++i;
  }
}

void RobotGeometry::set_state(const robot::LinkFrames& frames, double gripper_opening) {
  poses_ = robot::body_poses(frames, gripper_opening);
  for (int i = 0; i < kElementCount; ++i) {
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
