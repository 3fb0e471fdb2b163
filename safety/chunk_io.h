// Inputs of `i2a check` from files: the chunk (.npy), the start joint state
// (text) and the scene cloud (.ply or .npy). Parsers only: shapes and syntax
// are errors (exit 1); non-finite values are passed on, because a NaN in a
// chunk or a state is a verdict (non_finite_input), not a file problem.
// These allocate: set-up and I/O only.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "common/npy.h"
#include "common/status.h"
#include "robot/joint_types.h"
#include "safety/chunk_check.h"

namespace i2a::safety {

enum class QuaternionLayout : uint8_t { kXyzw, kWxyz };

// (1, L, 8) or (L, 8): xyz, quaternion (layout), openness; any float dtype.
Result<std::vector<ChunkPose>> chunk_from_npy(const NpyArray& array, QuaternionLayout layout,
                                              const std::string& name);

// Seven numbers separated by whitespace or commas ('#' starts a comment);
// "nan" and "inf" are read as such.
Result<robot::JointVector> parse_joint_text(std::string_view text, const std::string& name);

// (N, 3), (1, N, 3) or (H, W, 3) float arrays; non-finite points are kept
// (the scene counts and drops them).
Result<std::vector<Eigen::Vector3d>> cloud_from_npy(const NpyArray& array, const std::string& name);

}  // namespace i2a::safety
