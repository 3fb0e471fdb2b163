// Inputs, noise and outputs of one inference: plain spans with shapes, owned
// by the caller and only read (written, for outputs) during Engine::infer.
//
//   rgb           (B, ncam, 3, H, W) float32 in [0, 1]; camera 0 = front view,
//                 camera 1 = imagined goal image (Imagine2Act)
//   pcd           (B, ncam, 3, H, W) world xyz in metres per pixel
//   instruction   (B, tokens, dim)   CLIP token features; only when the policy
//                 uses instructions (else leave empty)
//   curr_gripper  (B, nhist, 7 or 8) xyz (m) + quaternion (policy order) [+ openness]
//   gt_matrix     (B, 4, 4)          T_obj, only for Imagine2Act policies
//   traj_len      L >= 1 (the length of the official trajectory_mask)
// Injected noise (replaying the reference), laid out as its manifest:
//   init (B, L, 9); pos_steps (S-1, B, L, 3); rot_steps (S-1, B, L, 6), where
//   index k is used at the k-th step (timestep T-1-k), none at the last.
// Output: trajectory (B, L, 8) = xyz (m), quaternion (policy order), openness
// probability.
#pragma once

#include <array>
#include <cstdint>
#include <initializer_list>
#include <span>
#include <string>

namespace i2a::runtime {

struct TensorSpan {
  std::span<const float> data;
  std::array<int64_t, 6> shape{};
  int ndim = 0;  // 0 = absent

  static TensorSpan of(std::span<const float> data, std::initializer_list<int64_t> shape) {
    TensorSpan t;
    t.data = data;
    for (int64_t d : shape) t.shape[static_cast<size_t>(t.ndim++)] = d;
    return t;
  }
  bool present() const { return ndim > 0; }
  int64_t dim(int i) const { return shape[static_cast<size_t>(i)]; }
  std::string shape_string() const;
};

struct PolicyInputs {
  TensorSpan rgb, pcd, instruction, curr_gripper, gt_matrix;
  int64_t traj_len = 1;
};

struct InjectedNoise {
  TensorSpan init, pos_steps, rot_steps;
};

// Replayed farthest-point-sampling decisions (the reference's fps_indices,
// (B, nfps) int64, each in [0, N)): used instead of the engine's own picks,
// as injected noise replaces its draws. FPS is a chain of argmax decisions;
// where the reference's margin between two candidates is ~1e-6 relative,
// float32 differences of that size decide it either way (docs/runtime.md).
struct InjectedDecisions {
  std::span<const int64_t> fps_indices;
  int64_t batch = 0, count = 0;
};

// Either a seed (Philox stream, docs/runtime.md) or injected draws, and
// optionally replayed sampling decisions.
struct NoiseSource {
  uint64_t seed = 0;
  const InjectedNoise* injected = nullptr;
  const InjectedDecisions* decisions = nullptr;
};

}  // namespace i2a::runtime
