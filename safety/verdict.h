// The collision check's verdict on one action chunk.
//
// Accepted, or rejected with the first failure along the path: the reason,
// the chunk index of the pose the failing segment leads to (the segment
// from the start to pose 0 has index 0), the path parameter s (and the time t
// when a time parameterisation was given; NaN otherwise), the robot body, the
// obstacle (a scene point, the table plane, a workspace wall, another body,
// a joint limit) and where it happened (scene frame). Plain data, no
// allocation: names are static strings.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>

#include <Eigen/Core>

namespace i2a::safety {

enum class Reason : uint8_t {
  kNone,              // accepted
  kCollision,         // a body (or the held object) against the scene
  kSelfCollision,     // two non-adjacent bodies
  kJointLimit,        // a pose or a path state past a joint limit
  kUnreachable,       // no inverse-kinematics solution for a pose
  kOutsideWorkspace,  // a pose outside the policy's workspace, or a body through a wall
  kNonFiniteInput,    // NaN or infinity in the chunk or the start state
};
const char* reason_name(Reason reason);  // "collision", "self_collision", ...

enum class ObstacleKind : uint8_t { kNone, kPoint, kPlane, kWall, kBody, kJointLimit };
const char* obstacle_kind_name(ObstacleKind kind);  // "point", "plane", "wall", "body", "joint_limit"

struct Verdict {
  bool accepted = true;
  Reason reason = Reason::kNone;
  int chunk_index = -1;
  double s = std::nan("");
  double t = std::nan("");
  const char* body = "";       // robot::body_name(), "held_object", or "" (pose-level failures)
  ObstacleKind obstacle_kind = ObstacleKind::kNone;
  const char* obstacle = "";   // "scene", "table", "wall x_max", another body's name, "joint4"
  Eigen::Vector3d where = Eigen::Vector3d::Constant(std::nan(""));  // contact / TCP, scene frame
  int states_checked = 0;

  static Verdict accept() { return Verdict(); }
};

// One line for stderr: "rejected: collision of hand with scene point at
// (0.1, 0.2, 0.8), chunk pose 3, s 1.25" or "accepted (N states checked)".
std::string verdict_summary(const Verdict& v);

// The verdict as a JSON object.
std::string verdict_json(const Verdict& v);

}  // namespace i2a::safety
