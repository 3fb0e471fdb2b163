// The collision check of one action chunk: nothing moves until the whole
// path the arm will follow is proven reachable, inside the joint limits and
// free of collisions with the scene and with itself.
//
// chunk (L TCP poses in the scene frame + gripper openness)
//   -> inverse kinematics per pose, each seeded by the previous solution
//   -> motion::JointPath from the PathStart through the solutions: the very
//      path the 1 kHz loop follows (the interpolation is shared, not copied)
//   -> states along s, spaced so that no point of any body (nor of the held
//      object) moves more than `margin` between two checked states: the step
//      is margin / max_b sum_j lever_arm(b, j) * max|dq_j/ds| over the step,
//      with JointPath::derivative_bound (docs/safety.md)
//   -> at every state: joint limits over the whole step (position_range),
//      self-collision of non-adjacent bodies, table plane, workspace walls
//      (hand, fingers, held object), the scene octree, the held object.
// All bodies are grown by `margin`, so a body that is free at two
// neighbouring states keeps at least margin/2 of clearance in between.
//
// Gripper: openness >= gripper_open_above opens the fingers to 0.08 m once
// the pose is reached (a held object is released there); a closed openness
// keeps the fingers where they are (a closing gripper stops on the object).
// A chunk that starts holding an object and opens at its last pose is a
// placing chunk: the held object may touch the scene in the states whose TCP
// is within `place_tolerance` of the last pose.
//
// Not used: fcl::continuousCollide (its conservative advancement does not
// support octrees and reports no collision; its naive mode checks ten
// samples). Octree queries: an element whose clearance (a lower bound from
// the octree's leaves near it, spent by the motion bound of every step) is
// positive is free without a query; otherwise FCL decides exactly.
// The check runs beside inference, not in the 1 kHz loop: it does not
// allocate its own memory after create() (the JointPath is fixed capacity),
// but FCL's queries and octomap's iterators allocate internally.
#pragma once

#include <array>
#include <memory>
#include <span>

#include <Eigen/Core>

#include "motion/joint_path.h"
#include "robot/franka_collision_model.h"
#include "safety/inverse_kinematics.h"
#include "safety/robot_geometry.h"
#include "safety/scene.h"
#include "safety/verdict.h"

namespace i2a::safety {

struct ChunkPose {
  Eigen::Vector3d position;         // TCP, scene frame
  Eigen::Vector4d quaternion_xyzw;  // not necessarily normalised
  double openness = 1.0;            // 1 open, 0 closed
};

struct CheckOptions {
  robot::RobotModel model = robot::RobotModel::kPanda;
  double margin = 0.01;              // metres, added to every body
  double gripper_open_above = 0.5;
  double place_tolerance = 0.03;     // metres of TCP distance from the last pose
  IkOptions ik;
};

struct CheckResult {
  Verdict verdict;
  motion::JointPath path;                                    // empty when rejected before it was built
  std::array<int, motion::JointPath::kMaxWaypoints> waypoint_chunk_index{};  // chunk pose of each waypoint
  std::array<robot::JointVector, motion::JointPath::kMaxWaypoints> ik_solutions{};
  int ik_count = 0;
};

class ChunkChecker {
 public:
  // `scene` must outlive the checker. Fails on a margin outside [0.001, 0.2] m.
  static Result<ChunkChecker> create(const Scene& scene, const CheckOptions& options);

  // `start_opening`: the gripper's measured opening (metres) at the start;
  // `start_path_speed` / `_acceleration`: ds/dt and d2s/dt2 at the start
  // (zero at rest), used only to report the time of a failure as
  // motion::PathTrajectory would reach it.
  CheckResult check(const motion::PathStart& start, double start_opening, std::span<const ChunkPose> chunk,
                    double start_path_speed = 0.0, double start_path_acceleration = 0.0);

  const CheckOptions& options() const { return options_; }

 private:
  ChunkChecker(const Scene& scene, const CheckOptions& options);

  struct StateFailure {
    bool failed = false;
    Reason reason = Reason::kNone;
    const char* body = "";
    ObstacleKind kind = ObstacleKind::kNone;
    const char* obstacle = "";
    Eigen::Vector3d where = Eigen::Vector3d::Constant(std::nan(""));
  };
  CheckResult check_path(const motion::PathStart& start, double start_opening, std::span<const ChunkPose> chunk);
  StateFailure check_state(const robot::JointVector& q, double opening, bool holding, bool allow_held_contact);
  double max_point_speed(const robot::JointVector& derivative_bound, bool holding) const;

  const Scene* scene_;
  CheckOptions options_;
  RobotGeometry geometry_;
  // lever_[b][j]: robot::lever_arm of body b about joint j + 1, margin included;
  // held_lever_[j] the same for the held object.
  std::array<std::array<double, robot::kArmDof>, robot::kBodyCount> lever_{};
  std::array<double, robot::kArmDof> held_lever_{};
  // Per robot element: how far it is known to be from the scene octree
  // along the current path (<= 0: unknown, query at the next state).
  std::array<double, RobotGeometry::kElementCount> clearance_{};
  // Spends each element's clearance by its body's motion bound over a step.
  void advance_clearances(const robot::JointVector& derivative_bound, double step);
  void reset_clearances();
  double leaf_clearance(int element) const;
  static constexpr double kClearanceLookahead = 0.03;  // metres
  // The held object's voxels, each grown by held_dilate_ voxels (>= margin).
  std::shared_ptr<fcl::CollisionObjectd> held_;
  int held_dilate_ = 0;
};

}  // namespace i2a::safety
