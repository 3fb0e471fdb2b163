// Object-action consistency monitor: does the end-effector's motion since
// the grasp agree with T_obj, the object motion the imagined goal asks for?
//
// Convention. Once the object is grasped it moves rigidly with the gripper,
// so the gripper motion since the grasp, T_act = a_t a_g^-1 (world frame,
// a_* = gripper-to-world poses), is also the object's motion. T_obj is
// stored in the policy's training convention: R_obj about the object's
// initial centroid c, t_obj = displacement of c. The monitor therefore puts
// T_act in the same convention before comparing:
//
//   R_act = R_t R_g^T,   p_act = T_act(c) - c = R_act (c - p_g) + p_t - c,
//   theta = arccos((tr(R_act^T R_obj) - 1) / 2),   d = |p_act - t_obj|.
//
// (The release's training loss instead compares t = p_e - R p_s, the motion
// about the world origin, with T_obj's centroid displacement; the two differ
// by (R - I) c, about 0.1 m for a 0.1 rad turn one metre from the origin,
// ten times the 1 cm tolerance. Comparing like with like needs c.)
//
// Penalties as in the release's soft pose loss: sigmoid(k_r (theta - tau_r))
// and sigmoid(k_t (d - tau_t)), k = 10, tau_r = 0.1 rad, tau_t = 0.01 m. A
// chunk is flagged `disagrees` when both tolerances are exceeded. Chunks
// still in transit naturally exceed them; the chunk that releases the object
// is the one that should agree. Pure functions, no allocation per check.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "goal/registration.h"
#include "goal/rigid_transform.h"

namespace i2a::goal {

struct ConsistencyConfig {
  double tau_rotation = 0.1;     // radians
  double tau_translation = 0.01; // metres
  double k_rotation = 10.0;
  double k_translation = 10.0;
};

struct ChunkConsistency {
  int chunk = 0;
  double theta = 0.0;            // radians
  double distance = 0.0;         // metres
  double rotation_penalty = 0.0;
  double translation_penalty = 0.0;
  bool exceeds_rotation = false;
  bool exceeds_translation = false;
  bool disagrees = false;        // both exceeded
  // When T_obj is not confident: the first alternative pose (the
  // registration's, centroid convention) the chunk agrees with (neither
  // tolerance exceeded), -1 for none. A cup turned about its axis is as
  // good a goal as the one T_obj chose.
  int matches_alternative = -1;
  RigidTransform t_act;          // centroid convention
};

struct ConsistencyReport {
  ConsistencyConfig config;
  // The verdict on T_obj the chunks are compared with (the goal stage's):
  // a disagreement with a T_obj that is not confident may be T_obj's.
  RegistrationVerdict t_obj_verdict = RegistrationVerdict::kConfident;
  std::vector<std::string> t_obj_reasons;
  int grasp_chunk = -1;          // chunk whose end pose is a_g (-1: given separately)
  std::vector<ChunkConsistency> chunks;
  int disagreeing = 0;
  std::string to_json() const;
};

class ConsistencyMonitor {
 public:
  // t_obj in the centroid convention about `centroid` (world).
  ConsistencyMonitor(const RigidTransform& t_obj, const Eigen::Vector3d& centroid, const ConsistencyConfig& config = {});
  // T_obj's verdict and, when it is not confident, the alternative poses
  // (centroid convention about the same centroid) chunks may agree with.
  void set_reference(RegistrationVerdict verdict, const std::vector<std::string>& reasons, const std::vector<RigidTransform>& alternatives);
  RegistrationVerdict verdict() const { return verdict_; }
  const std::vector<std::string>& reasons() const { return reasons_; }

  // T_act of a gripper pose relative to the grasp pose, centroid convention.
  RigidTransform object_motion(const RigidTransform& grasp, const RigidTransform& now) const;
  ChunkConsistency check(int chunk, const RigidTransform& grasp, const RigidTransform& chunk_end) const;

  const ConsistencyConfig& config() const { return config_; }

 private:
  RigidTransform t_obj_;
  Eigen::Vector3d centroid_;
  ConsistencyConfig config_;
  RegistrationVerdict verdict_ = RegistrationVerdict::kConfident;
  std::vector<std::string> reasons_;
  std::vector<RigidTransform> alternatives_;
};

// One gripper pose per waypoint: position (metres, world) and quaternion
// x, y, z, w (the release's quaternion order), optionally openness in [0, 1].
struct GripperWaypoint {
  RigidTransform pose;
  double openness = 1.0;
};

// Runs the monitor over predicted chunks. The grasp is the first waypoint
// (in chunk order) whose openness drops below 0.5 after having been above
// it (or `grasp` when given); every later chunk is checked with its last
// waypoint. Returns an empty report (grasp_chunk = -1, no chunks) when no
// grasp happens.
ConsistencyReport monitor_chunks(const ConsistencyMonitor& monitor, const std::vector<std::vector<GripperWaypoint>>& chunks,
                                 const RigidTransform* grasp = nullptr);

}  // namespace i2a::goal
