// The collision check of one action chunk: nothing moves until the whole
// path the arm will follow is proven reachable, inside the joint limits and
// free of collisions with the scene and with itself. The arm is the one its
// target describes (CheckOptions::model, robot/arm_model.h): the Panda / FR3
// with franka_description's capsules, or a CAN arm's serial chain with its
// spheres (safety/arm_bodies.h says what differs).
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
// check_path() checks a given JointPath instead (the one the loop's planner
// built from the running trajectory's state, so a blend from a moving start
// is what is checked), with the gripper's events attached to its waypoints;
// check() builds its path from the chunk's poses and runs the same
// densification and per-state checks (one implementation, check_along).
//
// The held object and the hand: franka_description's second hand capsule
// (hand z 0.10, along y) covers the open fingers' sweep, so it intersects
// every object held between the fingers. The held object is carried by the
// wrist, the hand and the fingers and is never checked against them (an
// allowed pair, robot::held_object_contact_allowed); it is checked against
// links 0-5. Unlike the simulated world (docs/world.md "Contacts"), the
// check keeps that capsule against the scene while holding: it proves the
// volume free, a superset of the closed fingers.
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
#include <cstdint>
#include <memory>
#include <span>

#include <Eigen/Core>

#include "motion/joint_path.h"
#include "robot/arm_model.h"
#include "robot/franka_collision_model.h"
#include "robot/franka_model.h"
#include "safety/arm_bodies.h"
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

// What the gripper does along a given joint path (check_path), attached to
// the path's waypoints.
//   kOpen: the fingers open to `width` (checked on the way out in steps of
//     at most the margin) once the waypoint is reached; a held object is
//     released there. A width at or below the current opening changes
//     nothing (the fingers close onto what they hold, as kClose).
//   kClose: a closing gripper stops on the object: the opening is kept. A
//     grasp inside a path carries the new object only from the next path.
struct GripperEvent {
  enum class Kind : uint8_t { kOpen, kClose };
  int waypoint = 0;  // -1: at the start, before moving; k: once waypoint k (0-based) is reached
  Kind kind = Kind::kOpen;
  double width = robot::kMaxGripperOpening;  // kOpen: metres, in [0, the arm's max_gripper_opening]
};

// The gripper along a path: the measured opening at its start (below the
// scene's gripper_closed_below with a held object in the scene: holding it)
// and the events in waypoint order. Holding at the start and opening at the
// last waypoint makes it a placing path (the held object may touch the
// scene within place_tolerance of the path's end).
struct PathGripper {
  double start_opening = robot::kMaxGripperOpening;
  std::span<const GripperEvent> events;
};

struct CheckOptions {
  // The arm (its target's RobotTarget::model()); the scene must be built
  // for the same geometry (SceneOptions::arm).
  robot::ArmModel model = robot::panda_arm();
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
  // `scene` must outlive the checker. Fails on a margin outside [0.001, 0.2] m
  // and on a scene built for another arm's geometry.
  static Result<ChunkChecker> create(const Scene& scene, const CheckOptions& options);

  // `start_opening`: the gripper's measured opening (metres) at the start;
  // `start_path_speed` / `_acceleration`: ds/dt and d2s/dt2 at the start
  // (zero at rest), used only to report the time of a failure as
  // motion::PathTrajectory would reach it.
  CheckResult check(const motion::PathStart& start, double start_opening, std::span<const ChunkPose> chunk,
                    double start_path_speed = 0.0, double start_path_acceleration = 0.0);

  // The collision check of a given path (built elsewhere, e.g. by the
  // loop's planner from a moving start), with the gripper's events.
  // verdict.chunk_index is the waypoint index (-1: the start). Bad events
  // (waypoint out of range or out of order, non-finite or out-of-range
  // width) and an empty path are rejected as non_finite_input.
  Verdict check_path(const motion::JointPath& path, const PathGripper& gripper, double start_path_speed = 0.0,
                     double start_path_acceleration = 0.0);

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
  CheckResult check_chunk(const motion::PathStart& start, double start_opening, std::span<const ChunkPose> chunk);
  // The densified check of `path` (shared by check and check_path);
  // `report_index[k]` is what a failure on the way to waypoint k reports
  // as chunk_index. Fills v (states_checked, or the first failure).
  void check_along(const motion::JointPath& path, double start_opening, std::span<const GripperEvent> events,
                   std::span<const int> report_index, Verdict* v);
  StateFailure check_state(const robot::JointVector& q, double opening, bool holding, bool allow_held_contact);
  double max_point_speed(const robot::JointVector& derivative_bound, bool holding) const;

  const Scene* scene_;
  CheckOptions options_;
  RobotGeometry geometry_;
  // The arm's bodies: allowed pairs, what the table and the walls bound,
  // bodies_.lever[b][j] the lever arm of body b about joint j + 1, margin
  // included; held_lever_[j] the same for the held object.
  ArmBodies bodies_;
  std::array<double, robot::kArmDof> held_lever_{};
  // Per robot element: how far it is known to be from the scene octree
  // along the current path (<= 0: unknown, query at the next state).
  std::array<double, RobotGeometry::kMaxElementCount> clearance_{};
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
