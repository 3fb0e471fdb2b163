// The scripted expert for the placing tasks, and its execution in the world.
//
// Plan (all top-down grasps, the gripper's z pointing down): pre-grasp 10 cm
// above the grasp, grasp (the TCP 18 mm below the object's top, or less on a
// short object, the fingers across the object's narrow side), lift (the
// object's bottom 4 cm above every object top), pre-place (the same height
// above the place pose), place (T_obj applied to the grasp pose, 3 mm above
// the surface, so the release settles it), retreat (10 cm up). Keyposes in the
// official convention (../shared/docs/imagine2act-training.md section 2.1):
// TCP position and quaternion xyzw in the world frame, openness 1 = open,
// 0 = closed, the openness being the gripper state after the keypose is
// reached: pre-grasp 1, grasp 0, lift 0, pre-place 0, place 1, retreat 1.
// The grasp yaw is chosen among the object's symmetric grasps as the one
// whose whole straight-line path the arm follows (inverse_kinematics.h, the
// same steps the execution takes), with the arm clear of the other objects
// at grasp and place, closest to the ready pose.
//
// Execution: straight lines between keyposes (position linear, orientation
// slerp, at most 5 mm and 2 degrees per step), joint positions by IK warm-
// started from the previous step, each step given to the world
// (world_sim.h), then the gripper commanded to the keypose's openness and
// stepped until it stops. Success: the paper's 2 cm and 10 degrees of the
// action object's final pose against its goal (scene.h's pose_error), with
// no failure recorded by the world.
#pragma once

#include <array>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "common/status.h"
#include "robot/joint_types.h"
#include "world/scene.h"
#include "world/scene_generator.h"
#include "world/world_sim.h"

namespace i2a::world {

struct Keypose {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();  // canonical sign: w > 0 (or x >= 0 when w = 0)
  double openness = 1.0;

  Eigen::Isometry3d pose() const;
  static Keypose from(const Eigen::Isometry3d& tcp, double openness);
  std::array<float, 8> as_vector() const;  // x y z qx qy qz qw openness
};

inline constexpr int kKeyposeCount = 6;
const char* keypose_name(int k);  // "pre_grasp", "grasp", "lift", "pre_place", "place", "retreat"

struct ExpertOptions {
  robot::RobotModel model = robot::RobotModel::kPanda;
  double pre_grasp_height = 0.10;
  double lift_clearance = 0.04;
  double place_gap = 0.003;
  double retreat_height = 0.10;
  double arm_clearance = 0.008;  // metres between the arm (capsules, fingers) and other objects at grasp and place
  double step_length = 0.005;    // straight-line execution: metres and radians per step at most
  double step_angle = 2.0 * 3.14159265358979323846 / 180.0;
};

struct ExpertPlan {
  std::array<Keypose, kKeyposeCount> keyposes;
  std::array<robot::JointVector, kKeyposeCount> joints{};  // joints at each keypose, reached along the straight-line path
  double grasp_yaw = 0.0;
  // The motion the plan applies to the object: T_obj, or T_obj composed with
  // a turn about the object's own axis its symmetry hides (when no grasp
  // works with T_obj itself).
  Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
};

// The ready pose's TCP, gripper open: every episode's first state.
Keypose initial_state(robot::RobotModel model = robot::RobotModel::kPanda);

// t_obj: the motion of the action object, origin convention (x' = R x + t),
// world frame: from the goal stage or from the known poses.
Result<ExpertPlan> plan_expert(const Scene& scene, const Eigen::Isometry3d& t_obj, const ExpertOptions& options = {});

// The known motion of the action object (goal pose * initial pose^-1).
Eigen::Isometry3d known_t_obj(const Scene& scene);

struct ExecutionOptions {
  double dt = 0.02;              // seconds per step (the gripper moves 2 mm per step)
  int gripper_steps = 100;       // at most, per keypose
};

struct ExecutionResult {
  bool completed = false;        // every step reachable
  std::string error;             // why not
  Failure failure;               // first failure the world recorded
  PoseError final_error;
  bool success = false;
  // Per keyframe k (0..5): the state observed before heading to keypose k,
  // and the states the TCP passed through on the way (k's dense trajectory,
  // first = the observed state, last = keypose k), subsampled to <= 16.
  std::vector<Keypose> frame_states;
  std::vector<std::vector<Keypose>> segments;
  int64_t steps = 0;
};

// `observe(k, world)` is called at keyframe k before the arm moves to keypose
// k (may be empty). world must start at the ready pose, gripper open.
ExecutionResult execute_plan(WorldSim* world, const ExpertPlan& plan, const ExpertOptions& expert, const ExecutionOptions& options,
                             const std::function<void(int, const WorldSim&)>& observe);

// Scene `index` of `seed` whose expert plan (with the known T_obj) is
// reachable: attempts 0, 1, ... of generate_candidate() until one is, at
// most `max_attempts`.
Result<Scene> generate_scene(uint64_t seed, uint64_t index, const GeneratorOptions& generator = {}, const ExpertOptions& expert = {},
                             int max_attempts = 200);

}  // namespace i2a::world
