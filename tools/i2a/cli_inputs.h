// Argument and file readers shared by the robot-side commands (i2a check,
// i2a move): comma-separated numbers, a scene cloud from .ply or .npy.
// Allocate; set-up only.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "common/status.h"

namespace i2a::cli {

// Comma-separated finite numbers, exactly `count` of them.
bool parse_list(const std::string& text, size_t count, std::vector<double>* out);
// One finite number, the whole text.
bool parse_number(const std::string& text, double* out);
// A point cloud, scene frame: PLY (goal/ply_io.h) or .npy of shape (N, 3),
// (1, N, 3) or (H, W, 3); errors name the file.
Result<std::vector<Eigen::Vector3d>> read_cloud(const std::string& path);

}  // namespace i2a::cli
