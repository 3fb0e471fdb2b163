// Connected components of selected pixels of an organised point image:
// 4-neighbours are joined when their world points are closer than
// join_distance (metres), so a depth discontinuity splits a component even
// where the pixels touch. Components are returned in raster order of their
// first pixel, each as ascending pixel indices. Deterministic.
#pragma once

#include <cstdint>
#include <vector>

#include "goal/scene_points.h"

namespace i2a::goal {

std::vector<std::vector<size_t>> pixel_components(const ScenePoints& scene, const std::vector<uint8_t>& selected, double join_distance);

}  // namespace i2a::goal
