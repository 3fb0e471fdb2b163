// Up-front checks of an inference's inputs (policy_engine.h): every failure
// names the input and the problem, before anything is computed.
#include <algorithm>
#include <cmath>
#include <string>

#include "runtime/policy_engine.h"
#include "runtime/pose_convert.h"

namespace i2a::runtime {
namespace {

std::string dims_string(std::initializer_list<int64_t> dims) {
  std::string s = "(";
  size_t i = 0;
  for (int64_t d : dims) s += (i++ ? ", " : "") + std::to_string(d);
  return s + (dims.size() == 1 ? ",)" : ")");
}

Status check_shape(const char* name, const TensorSpan& t, std::initializer_list<int64_t> expected) {
  if (!t.present()) return Status::error(std::string("input '") + name + "': missing, expected shape " + dims_string(expected));
  bool ok = t.ndim == static_cast<int>(expected.size());
  int i = 0;
  for (int64_t d : expected) ok = ok && t.dim(i++) == d;
  if (!ok) {
    return Status::error(std::string("input '") + name + "': expected shape " + dims_string(expected) + ", got " +
                         t.shape_string());
  }
  int64_t n = 1;
  for (int64_t d : expected) n *= d;
  if (static_cast<int64_t>(t.data.size()) != n) {
    return Status::error(std::string("input '") + name + "': shape " + t.shape_string() + " needs " +
                         std::to_string(n) + " values, got " + std::to_string(t.data.size()));
  }
  return Status::ok();
}

Status check_finite(const char* name, const TensorSpan& t) {
  for (size_t i = 0; i < t.data.size(); ++i) {
    if (!std::isfinite(t.data[i])) {
      return Status::error(std::string("input '") + name + "': element " + std::to_string(i) + " is " +
                           (std::isnan(t.data[i]) ? "NaN" : "infinite") + "; inputs must be finite");
    }
  }
  return Status::ok();
}

}  // namespace

std::string TensorSpan::shape_string() const {
  std::string s = "(";
  for (int i = 0; i < ndim; ++i) s += (i ? ", " : "") + std::to_string(shape[static_cast<size_t>(i)]);
  return s + (ndim == 1 ? ",)" : ")");
}

Status validate_inputs(const model_format::PolicyConfig& c, const EngineOptions& limits, const PolicyInputs& in,
                       const NoiseSource& noise) {
  if (!in.rgb.present()) return Status::error("input 'rgb_obs': missing");
  const int64_t B = in.rgb.dim(0);
  if (in.rgb.ndim < 1 || B < 1) return Status::error("input 'rgb_obs': batch size must be >= 1, got shape " + in.rgb.shape_string());
  if (B > limits.max_batch) {
    return Status::error("input 'rgb_obs': batch " + std::to_string(B) + " exceeds the prepared maximum " +
                         std::to_string(limits.max_batch));
  }
  const int64_t L = in.traj_len;
  if (L < 1 || L > limits.max_traj_len) {
    return Status::error("input 'trajectory_mask': trajectory length " + std::to_string(L) +
                         " outside the prepared range [1, " + std::to_string(limits.max_traj_len) + "]");
  }
  const int64_t ncam = c.num_cameras, H = c.image_height, W = c.image_width;
  I2A_RETURN_IF_ERROR(check_shape("rgb_obs", in.rgb, {B, ncam, 3, H, W}));
  I2A_RETURN_IF_ERROR(check_shape("pcd_obs", in.pcd, {B, ncam, 3, H, W}));
  if (in.curr_gripper.present() && in.curr_gripper.ndim == 3 && in.curr_gripper.dim(2) == 7) {
    I2A_RETURN_IF_ERROR(check_shape("curr_gripper", in.curr_gripper, {B, c.nhist, 7}));
  } else {
    I2A_RETURN_IF_ERROR(check_shape("curr_gripper", in.curr_gripper, {B, c.nhist, 8}));
  }
  if (c.use_instruction) {
    I2A_RETURN_IF_ERROR(check_shape("instruction", in.instruction, {B, c.instruction_tokens, c.instruction_dim}));
  }
  if (c.has_transformation_token()) I2A_RETURN_IF_ERROR(check_shape("gt_matrix", in.gt_matrix, {B, 4, 4}));

  I2A_RETURN_IF_ERROR(check_finite("rgb_obs", in.rgb));
  I2A_RETURN_IF_ERROR(check_finite("pcd_obs", in.pcd));
  I2A_RETURN_IF_ERROR(check_finite("curr_gripper", in.curr_gripper));
  if (c.use_instruction) I2A_RETURN_IF_ERROR(check_finite("instruction", in.instruction));
  if (c.has_transformation_token()) I2A_RETURN_IF_ERROR(check_finite("gt_matrix", in.gt_matrix));

  // The gripper history must lie inside the workspace the policy was trained
  // for: positions outside normalise beyond [-1, 1] and the policy's output
  // there is meaningless.
  const WorkspaceBounds bounds = make_bounds(c.bounds_min, c.bounds_max);
  const int64_t gdim = in.curr_gripper.dim(2);
  for (int64_t b = 0; b < B; ++b) {
    for (int64_t i = 0; i < c.nhist; ++i) {
      const float* g = in.curr_gripper.data.data() + (b * c.nhist + i) * gdim;
      for (int a = 0; a < 3; ++a) {
        if (g[a] < bounds.min[static_cast<size_t>(a)] || g[a] > bounds.max[static_cast<size_t>(a)]) {
          static const char* kAxis = "xyz";
          return Status::error("input 'curr_gripper': batch " + std::to_string(b) + " history " + std::to_string(i) +
                               " " + kAxis[a] + " = " + std::to_string(g[a]) + " m is outside the workspace bounds [" +
                               std::to_string(bounds.min[static_cast<size_t>(a)]) + ", " +
                               std::to_string(bounds.max[static_cast<size_t>(a)]) + "]");
        }
      }
      const float qn = g[3] * g[3] + g[4] * g[4] + g[5] * g[5] + g[6] * g[6];
      if (!(qn > 1e-12f) || !std::isfinite(qn)) {
        return Status::error("input 'curr_gripper': batch " + std::to_string(b) + " history " + std::to_string(i) +
                             (qn > 1e-12f ? " has a quaternion too large to normalise" : " has a zero quaternion"));
      }
    }
  }

  if (noise.injected != nullptr) {
    const int64_t k = static_cast<int64_t>(c.diffusion.inference_steps) - 1;
    I2A_RETURN_IF_ERROR(check_shape("noise_init", noise.injected->init, {B, L, 9}));
    I2A_RETURN_IF_ERROR(check_shape("noise_pos_steps", noise.injected->pos_steps, {k, B, L, 3}));
    I2A_RETURN_IF_ERROR(check_shape("noise_rot_steps", noise.injected->rot_steps, {k, B, L, 6}));
    I2A_RETURN_IF_ERROR(check_finite("noise_init", noise.injected->init));
    I2A_RETURN_IF_ERROR(check_finite("noise_pos_steps", noise.injected->pos_steps));
    I2A_RETURN_IF_ERROR(check_finite("noise_rot_steps", noise.injected->rot_steps));
  }
  if (noise.decisions != nullptr) {
    const int64_t n = static_cast<int64_t>(c.num_cameras) * (c.image_height / 8) * (c.image_width / 8);
    const int64_t count = std::max<int64_t>(n / c.fps_factor, 1);
    const InjectedDecisions& dec = *noise.decisions;
    if (dec.batch != B || dec.count != count || static_cast<int64_t>(dec.fps_indices.size()) != B * count) {
      return Status::error("decisions 'fps_indices': expected shape (" + std::to_string(B) + ", " +
                           std::to_string(count) + "), got (" + std::to_string(dec.batch) + ", " +
                           std::to_string(dec.count) + ")");
    }
    for (size_t i = 0; i < dec.fps_indices.size(); ++i) {
      const int64_t v = dec.fps_indices[i];
      if (v < 0 || v >= n) {
        return Status::error("decisions 'fps_indices': element " + std::to_string(i) + " = " + std::to_string(v) +
                             " is not a token index in [0, " + std::to_string(n) + ")");
      }
    }
  }
  return Status::ok();
}

}  // namespace i2a::runtime
