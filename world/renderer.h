// Renders a scene from the RLBench front camera (front_camera.h): RGB, the
// world point image (xyz per pixel) with a depth test, camera depth, and an
// id image (which object each pixel shows) from which the goal stage's masks
// come.
//
// Method: ray casting of the analytic primitives (shapes.h), one ray per
// pixel centre (u, v integer, the goal stage's convention). Chosen over
// rasterising surface samples because it is exact (no holes, no sample
// density to tune, the depth test is the ray's first hit), cheap with the
// handful of primitives a scene has (each object only tests the pixels of
// its projected bounding box) and gives the same bits on every machine.
// The static part (table top, floor) is cast once in create(); render()
// copies it and draws objects and, optionally, the robot (capsules and
// finger boxes of robot/franka_collision_model.h) over it.
//
// Pixels that hit nothing: RGB 0, xyz 0, depth 0, id kNothing. Shading is
// Lambertian from a fixed light plus ambient, so colours are deterministic.
// render() allocates nothing once the view has been made by make_view().
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Geometry>

#include "common/status.h"
#include "robot/franka_kinematics.h"
#include "goal/camera.h"
#include "goal/rigid_transform.h"
#include "world/scene.h"

namespace i2a::world {

inline constexpr int8_t kNothing = -1, kTableId = -2, kFloorId = -3, kRobotId = -4;

struct RenderedView {
  int size = 0;
  std::vector<uint8_t> rgb;   // (size, size, 3) RGB
  std::vector<float> xyz;     // (size, size, 3) world metres
  std::vector<float> depth;   // (size, size) camera z, 0 = nothing
  std::vector<int8_t> id;     // (size, size) object index or k* above
};

// The robot as drawn: base pose in the world, link frames in the base frame,
// gripper opening (distance between the pads).
struct RobotDrawing {
  Eigen::Isometry3d base = Eigen::Isometry3d::Identity();
  robot::LinkFrames frames;
  double opening = 0.08;
};

// The renderer's shading of a surface of colour `c` with outward normal n
// (world frame): ambient 0.45 plus 0.55 of a fixed light's Lambert term.
Rgb shade_color(const Rgb& c, const Eigen::Vector3d& normal_world);

class Renderer {
 public:
  // size: image width = height, 8..2048.
  static Result<Renderer> create(int size, const Table& table = Table{});

  int size() const { return size_; }
  RenderedView make_view() const;
  // `robot` may be null (objects only). `view` must come from make_view().
  void render(const Scene& scene, const RobotDrawing* robot, RenderedView* view) const;

 private:
  int size_ = 0;
  Eigen::Vector3d origin_;                // camera centre, world
  goal::RigidTransform w2c_;
  goal::Intrinsics k_;
  std::vector<Eigen::Vector3d> dirs_;     // per pixel, world, camera-z component 1 (t = depth)
  std::vector<double> inv_norm_;          // 1 / |dirs_[i]|
  RenderedView background_;
};

}  // namespace i2a::world
