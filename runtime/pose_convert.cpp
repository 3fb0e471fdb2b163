#include "runtime/pose_convert.h"

#include <cmath>

namespace i2a::runtime {
namespace {

std::array<float, 3> normalize3(const std::array<float, 3>& v) {
  float mag = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  if (!(mag >= 1e-8f)) mag = mag != mag ? mag : 1e-8f;
  return {v[0] / mag, v[1] / mag, v[2] / mag};
}

std::array<float, 3> cross(const std::array<float, 3>& u, const std::array<float, 3>& v) {
  return {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
}

}  // namespace

WorkspaceBounds make_bounds(const std::array<double, 3>& min, const std::array<double, 3>& max) {
  WorkspaceBounds b;
  for (int i = 0; i < 3; ++i) {
    b.min[i] = static_cast<float>(min[i]);
    b.max[i] = static_cast<float>(max[i]);
    b.range[i] = b.max[i] - b.min[i];
  }
  return b;
}

float normalise_coordinate(float p, const WorkspaceBounds& b, int axis) {
  return (p - b.min[axis]) / b.range[axis] * 2.0f - 1.0f;
}

float unnormalise_coordinate(float p, const WorkspaceBounds& b, int axis) {
  return (p + 1.0f) / 2.0f * b.range[axis] + b.min[axis];
}

std::array<float, 9> quaternion_wxyz_to_matrix(const std::array<float, 4>& q) {
  const float r = q[0], i = q[1], j = q[2], k = q[3];
  const float two_s = 2.0f / (r * r + i * i + j * j + k * k);
  return {1 - two_s * (j * j + k * k), two_s * (i * j - k * r), two_s * (i * k + j * r),
          two_s * (i * j + k * r),     1 - two_s * (i * i + k * k), two_s * (j * k - i * r),
          two_s * (i * k - j * r),     two_s * (j * k + i * r),     1 - two_s * (i * i + j * j)};
}

std::array<float, 9> ortho6d_to_matrix(const float* six) {
  const std::array<float, 3> x = normalize3({six[0], six[1], six[2]});
  const std::array<float, 3> y_raw = {six[3], six[4], six[5]};
  const std::array<float, 3> z = normalize3(cross(x, y_raw));
  const std::array<float, 3> y = cross(z, x);
  return {x[0], y[0], z[0], x[1], y[1], z[1], x[2], y[2], z[2]};
}

std::array<float, 4> matrix_to_quaternion_wxyz(const std::array<float, 9>& m) {
  const float m00 = m[0], m01 = m[1], m02 = m[2], m10 = m[3], m11 = m[4], m12 = m[5], m20 = m[6],
              m21 = m[7], m22 = m[8];
  const float sq[4] = {1.0f + m00 + m11 + m22, 1.0f + m00 - m11 - m22, 1.0f - m00 + m11 - m22,
                       1.0f - m00 - m11 + m22};
  float q_abs[4];
  for (int i = 0; i < 4; ++i) q_abs[i] = sq[i] > 0.0f ? std::sqrt(sq[i]) : 0.0f;
  const float cand[4][4] = {
      {q_abs[0] * q_abs[0], m21 - m12, m02 - m20, m10 - m01},
      {m21 - m12, q_abs[1] * q_abs[1], m10 + m01, m02 + m20},
      {m02 - m20, m10 + m01, q_abs[2] * q_abs[2], m12 + m21},
      {m10 - m01, m20 + m02, m21 + m12, q_abs[3] * q_abs[3]},
  };
  int best = 0;
  for (int i = 1; i < 4; ++i)
    if (q_abs[i] > q_abs[best]) best = i;
  const float denom = 2.0f * (q_abs[best] > 0.1f ? q_abs[best] : 0.1f);
  return {cand[best][0] / denom, cand[best][1] / denom, cand[best][2] / denom, cand[best][3] / denom};
}

void gripper_to_internal(const float* in, const WorkspaceBounds& b, bool xyzw_order, float* out) {
  for (int a = 0; a < 3; ++a) out[a] = normalise_coordinate(in[a], b, a);
  const float* q = in + 3;
  float norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  if (!(norm >= 1e-10f)) norm = norm != norm ? norm : 1e-10f;
  const float n[4] = {q[0] / norm, q[1] / norm, q[2] / norm, q[3] / norm};
  const std::array<float, 4> wxyz =
      xyzw_order ? std::array<float, 4>{n[3], n[0], n[1], n[2]} : std::array<float, 4>{n[0], n[1], n[2], n[3]};
  const std::array<float, 9> m = quaternion_wxyz_to_matrix(wxyz);
  out[3] = m[0];
  out[4] = m[3];
  out[5] = m[6];
  out[6] = m[1];
  out[7] = m[4];
  out[8] = m[7];
}

void internal_to_pose(const float* in, const WorkspaceBounds& b, bool xyzw_order, float* out) {
  for (int a = 0; a < 3; ++a) out[a] = unnormalise_coordinate(in[a], b, a);
  const std::array<float, 4> q = matrix_to_quaternion_wxyz(ortho6d_to_matrix(in + 3));
  if (xyzw_order) {
    out[3] = q[1];
    out[4] = q[2];
    out[5] = q[3];
    out[6] = q[0];
  } else {
    for (int i = 0; i < 4; ++i) out[3 + i] = q[static_cast<size_t>(i)];
  }
}

float sigmoid(float x) { return 1.0f / (1.0f + std::exp(-x)); }

}  // namespace i2a::runtime
