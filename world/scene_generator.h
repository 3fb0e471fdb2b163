// Procedural placing scenes from a seed, counter-based: scene `index` of
// seed `seed`, attempt `k`, draws from its own SplitMix64 stream
// (seed, index, k hashed together), so any scene is reproduced without
// generating the ones before it.
//
// A scene: the action object (a box, square or at least 1.6 times as long as
// wide, or a cylinder, the gripper can span), the
// anchor (on_top: a wide box or a plate; inside: a cup; beside: any shape),
// 0-2 distractors, random yaws and colours, footprints at least `clearance`
// apart on the workspace part of the table. The goal pose of the action
// object relative to the anchor follows the family (centred on the anchor's
// top or on the cup's inner floor, or on the table at a side of the anchor
// with a gap), its yaw change limited to +-max_yaw_change so that a
// top-down grasp stays within the wrist's range. generate_candidate() gives
// one attempt and says why it is rejected; feasible scenes (the expert's
// plan reachable) come from expert.h's generate_scene().
#pragma once

#include <cstdint>

#include "common/status.h"
#include "world/scene.h"

namespace i2a::world {

struct GeneratorOptions {
  Eigen::Vector2d region_min = Eigen::Vector2d(-0.05, -0.25);  // world xy of object centres
  Eigen::Vector2d region_max = Eigen::Vector2d(0.30, 0.25);
  double clearance = 0.06;        // between footprints (room for the fingers)
  double max_yaw_change = 1.0;    // radians, |yaw(goal) - yaw(initial)| of the action object
  int max_distractors = 2;
  int families = 3;               // draw among the first n of on_top, inside, beside
};

uint64_t scene_stream_seed(uint64_t seed, uint64_t index, uint64_t attempt);

Result<Scene> generate_candidate(uint64_t seed, uint64_t index, uint64_t attempt, const GeneratorOptions& options = {});

}  // namespace i2a::world
