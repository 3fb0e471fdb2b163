// The tabletop scene: a table, coloured primitive objects with poses, and the
// placing task (which object goes where relative to which anchor).
//
// Frames: the world frame of the RLBench scenes (z up, metres). The table top
// is the plane z = table.height over a rectangle; the floor is z = 0. The
// robot's base stands on the table at kRobotBase (world <- base). An
// object's pose maps its local frame (shapes.h: origin at the bottom centre)
// to the world.
//
// Sizes are fixed (kMaxObjects): a scene is a value, copied freely, and the
// simulator never allocates to hold one.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include <Eigen/Geometry>

#include "world/shapes.h"

namespace i2a::world {

inline constexpr int kMaxObjects = 6;

using Rgb = std::array<uint8_t, 3>;

struct Table {
  double height = 0.752;                         // RLBench's table top
  Eigen::Vector2d min = Eigen::Vector2d(-0.55, -0.65), max = Eigen::Vector2d(0.60, 0.65);
  Rgb color = {150, 111, 74};
  Rgb floor_color = {90, 90, 96};
};

// The Franka's base in the world: on the table, 0.30 m behind the workspace
// centre line, facing +x (towards the front camera).
Eigen::Isometry3d robot_base_pose();

struct Object {
  Shape shape;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  Rgb color = {200, 50, 50};
  bool symmetric_about_z = false;  // cylinders and cups: yaw does not matter
  int yaw_symmetry = 1;            // order of the rotation symmetry about local z (box: 2, square box: 4)
};

enum class TaskFamily : uint8_t { kOnTop, kInside, kBeside };
enum class Side : uint8_t { kLeft, kRight, kFront, kBack };  // +y, -y, +x (towards the camera), -x

// Instruction ids: one per (family, side); 6 in all.
inline constexpr int kInstructionCount = 6;

struct Task {
  TaskFamily family = TaskFamily::kOnTop;
  Side side = Side::kLeft;             // kBeside only
  int action = 0;                      // object index
  int anchor = 1;                      // object index
  Eigen::Isometry3d goal_in_anchor = Eigen::Isometry3d::Identity();  // action's goal pose in the anchor's frame
  int instruction_id() const;
};

struct Scene {
  Table table;
  std::array<Object, kMaxObjects> objects{};
  int object_count = 0;
  Task task;
  uint64_t seed = 0;
  uint64_t index = 0;

  Eigen::Isometry3d goal_pose() const { return objects[task.anchor].pose * task.goal_in_anchor; }
  // The scene with the action object at its goal pose.
  Scene goal_configuration() const;
};

const char* family_name(TaskFamily f);  // "on_top", "inside", "beside"
const char* side_name(Side s);          // "left", "right", "front", "back"
// "put the red box on top of the blue box": the instruction a CLIP encoder
// would have read; here only documentation, see instruction_embedding().
std::string instruction_text(const Scene& scene);

// Pose error of `actual` against `goal` for object `o`: translation of the
// origin (metres) and rotation (radians) modulo the object's symmetry about
// its local z axis.
struct PoseError {
  double position = 0.0;
  double angle = 0.0;
};
PoseError pose_error(const Object& o, const Eigen::Isometry3d& actual, const Eigen::Isometry3d& goal);

// Success: the paper's 2 cm and 10 degrees.
inline constexpr double kSuccessPosition = 0.02;
inline constexpr double kSuccessAngle = 10.0 * 3.14159265358979323846 / 180.0;
inline bool is_success(const PoseError& e) { return e.position <= kSuccessPosition && e.angle <= kSuccessAngle; }

}  // namespace i2a::world
