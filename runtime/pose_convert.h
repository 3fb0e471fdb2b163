// Pose conversions at the policy's interface (policy doc §3 and §10), with
// the reference's float32 operation order. Quaternions: `order` names the
// interface order; internally the reference works in wxyz.
//
//   normalise_position: p' = (p - min) / (max - min) * 2 - 1, bounds as float32
//   gripper_to_internal: (xyz, quat) -> (xyz', 6D = matrix col0 then col1)
//   internal_to_pose:    (xyz', 6D) -> (xyz world, quat in `order`)
#pragma once

#include <array>

namespace i2a::runtime {

struct WorkspaceBounds {
  std::array<float, 3> min{};  // float32 casts of the policy's float64 bounds
  std::array<float, 3> range{};  // max - min, computed in float32
  std::array<float, 3> max{};
};
WorkspaceBounds make_bounds(const std::array<double, 3>& min, const std::array<double, 3>& max);

float normalise_coordinate(float p, const WorkspaceBounds& b, int axis);
float unnormalise_coordinate(float p, const WorkspaceBounds& b, int axis);

// in: xyz (3) + quaternion (4, `xyzw_order` ? xyzw : wxyz); out: 9 floats.
void gripper_to_internal(const float* in, const WorkspaceBounds& b, bool xyzw_order, float* out);
// in: 9 floats (normalised xyz, 6D); out: xyz (world) + quaternion (4) = 7.
void internal_to_pose(const float* in, const WorkspaceBounds& b, bool xyzw_order, float* out);

// Pieces, exposed for tests: PyTorch3D's rules, float32.
std::array<float, 9> quaternion_wxyz_to_matrix(const std::array<float, 4>& q);
std::array<float, 9> ortho6d_to_matrix(const float* six);
std::array<float, 4> matrix_to_quaternion_wxyz(const std::array<float, 9>& m);

float sigmoid(float x);

}  // namespace i2a::runtime
