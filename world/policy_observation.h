// The policy's observation of the world, built one way for the
// demonstrations on disk (demonstrations.h) and for the policy at run time
// (demo/): whatever the training code reads from disk, the runtime feeds
// the engine from the same functions, so the two cannot drift apart.
//
//   front camera  rgb (3, H, W) uint8 planes / world xyz (3, H, W) float32
//                 planes of a RenderedView (H = W = view size);
//   goal camera   the goal stage's goal image: rgb (3, H, W) float32 in
//                 [0, 1] (value / 255) and world xyz (3, H, W) float32;
//   gripper       the TCP pose and the commanded gripper state (1 open,
//                 0 closed) as x y z qx qy qz qw openness (Keypose's sign);
//   engine rgb    the runtime takes rgb in [0, 1]: uint8 / 255.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include <Eigen/Geometry>

#include "goal/point_image_render.h"
#include "world/renderer.h"

namespace i2a::world {

// (H, W, 3) interleaved -> (3, H, W) planes; `chw` holds 3 * size * size.
void rgb_planes(const RenderedView& view, std::span<uint8_t> chw);
void xyz_planes(const RenderedView& view, std::span<float> chw);
// The goal stage's goal image (size x size); both spans hold 3 * size * size.
void goal_planes(const goal::PointImage& image, int size, std::span<float> rgb_chw, std::span<float> xyz_chw);
// uint8 planes -> the engine's [0, 1] floats.
void engine_rgb(std::span<const uint8_t> chw, std::span<float> out);
// The current gripper state: TCP pose (world) and the commanded opening
// (metres; above 0 is "open", as the expert's execution records it).
std::array<float, 8> gripper_state(const Eigen::Isometry3d& tcp, double commanded_opening);

}  // namespace i2a::world
