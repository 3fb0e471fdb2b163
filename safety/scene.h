// The static scene the arm is checked against, built once per observation:
// - an octomap octree (occupied leaves at `resolution`) of the world point
//   cloud, with the table's points, the robot's own points and the held
//   object's points taken out;
// - the table as a plane (solid below table_z);
// - the policy's workspace bounds as six walls (solid outside the box);
// - the held object, if any, as points in the hand frame (it moves with the
//   hand; it is checked against the scene and is not an obstacle itself).
//
// Order: table points (below table_z + table_band) first; then the held
// object, either given (a cloud in the scene frame, e.g. the goal stage's
// action-object mask; scene points within a voxel of it are its points) or
// found from the points between the closed fingers, grown through
// neighbouring points (within `held_link_distance`, outside the arm's own
// volumes, at most `held_search_radius` from the TCP); then robot points:
// inside any of the arm's volumes at q0 grown by `robot_filter_margin`.
// The arm is SceneOptions::arm: the Franka's capsules and finger boxes, or
// a serial chain's spheres (a CAN arm). A chain has no finger geometry, so
// kBetweenFingers finds no held object for it: give the object (kGiven),
// or the check sees it as an obstacle touching link7 (a refusal, never a
// missed contact).
// Build allocates.
#pragma once

#include <cstddef>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include <Eigen/Geometry>
#include <fcl/narrowphase/collision_object.h>

#include "common/status.h"
#include "robot/arm_model.h"
#include "robot/franka_collision_model.h"
#include "robot/franka_kinematics.h"
#include "robot/franka_model.h"

namespace octomap {
class OcTree;
}

namespace i2a::safety {

struct WorkspaceBox {
  Eigen::Vector3d min;
  Eigen::Vector3d max;
};

// RLBench's exported Panda puts link0 at about (-0.30, 0, 0.752) in the
// scene frame, unrotated (docs/safety.md).
Eigen::Isometry3d rlbench_default_base();
Eigen::Isometry3d base_from_xyz_yaw(double x, double y, double z, double yaw);

enum class HeldObjectSource : uint8_t { kNone, kBetweenFingers, kGiven };

struct SceneOptions {
  robot::ArmModel arm = robot::panda_arm();  // whose volumes the robot filter removes
  Eigen::Isometry3d base = rlbench_default_base();
  double resolution = 0.005;          // octree leaf size, metres
  bool table = true;
  double table_z = 0.752;             // the plane; points below table_z + table_band are the table
  double table_band = 0.01;
  std::optional<WorkspaceBox> workspace;
  double robot_filter_margin = 0.02;
  HeldObjectSource held = HeldObjectSource::kBetweenFingers;
  double gripper_closed_below = 0.07;  // metres: a start opening below this may hold something
  double held_link_distance = 0.01;
  double held_search_radius = 0.25;
};

struct SceneStats {
  size_t input_points = 0;
  size_t non_finite = 0;
  size_t table = 0;
  size_t robot = 0;
  size_t held = 0;
  size_t obstacle = 0;      // points in the octree
  size_t occupied_leaves = 0;
};

class Scene {
 public:
  // `points` in the scene frame; `q0` and `opening0` the arm's state when the
  // cloud was taken (for the robot filter and the held object).
  static Result<Scene> build(std::span<const Eigen::Vector3d> points, const robot::JointVector& q0,
                             double opening0, const SceneOptions& options,
                             std::span<const Eigen::Vector3d> held_points = {});

  const SceneOptions& options() const { return options_; }
  const SceneStats& stats() const { return stats_; }
  const std::vector<Eigen::Vector3d>& obstacle_points() const { return obstacle_points_; }  // scene frame
  bool has_held_object() const { return !held_in_hand_.empty(); }
  const std::vector<Eigen::Vector3d>& held_points_in_hand() const { return held_in_hand_; }

  // FCL objects (null when absent). The held object's geometry is built by
  // the checker, grown by its margin.
  const fcl::CollisionObjectd* octree() const { return octree_.get(); }
  const octomap::OcTree* octomap() const { return tree_.get(); }
  const fcl::CollisionObjectd* table() const { return table_.get(); }
  int wall_count() const { return static_cast<int>(walls_.size()); }
  const fcl::CollisionObjectd& wall(int i) const { return *walls_[i]; }
  static const char* wall_name(int i);  // "x_min", "x_max", ...

 private:
  SceneOptions options_;
  SceneStats stats_;
  std::vector<Eigen::Vector3d> obstacle_points_;
  std::vector<Eigen::Vector3d> held_in_hand_;
  std::shared_ptr<octomap::OcTree> tree_;
  std::shared_ptr<fcl::CollisionObjectd> octree_;
  std::shared_ptr<fcl::CollisionObjectd> table_;
  std::vector<std::shared_ptr<fcl::CollisionObjectd>> walls_;
};

// True when p lies inside one of the Franka's volumes (posed by `poses`) grown by `margin`.
bool inside_robot(const robot::BodyPoses& poses, const Eigen::Vector3d& p, double margin);

// True when p lies inside one of a serial chain's spheres (links posed by `frames`) grown by `margin`.
bool inside_chain(const robot::SerialChain& chain, const robot::LinkFrames& frames, const Eigen::Vector3d& p,
                  double margin);

// Occupied-leaf octree of `points` (one leaf per distinct voxel), each point's
// voxel dilated by `dilate` voxels along every axis.
std::shared_ptr<octomap::OcTree> build_octree(std::span<const Eigen::Vector3d> points, double resolution,
                                              int dilate = 0);

// An FCL collision object around an octree (identity transform).
std::shared_ptr<fcl::CollisionObjectd> octree_object(std::shared_ptr<octomap::OcTree> tree);

}  // namespace i2a::safety
