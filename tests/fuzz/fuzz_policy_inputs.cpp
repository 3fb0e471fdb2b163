// Fuzz target: an arbitrary .npy image used as one input of an inference
// (the first byte picks which) must be rejected by validate_inputs() with a
// message, or accepted only when its shape, values and gripper bounds are
// valid; accepted gripper histories convert to finite internal poses.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

#include "common/npy.h"
#include "model_format/policy_config.h"
#include "runtime/policy_engine.h"
#include "runtime/pose_convert.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  using namespace i2a;
  model_format::PolicyConfig c = model_format::paper_config();
  c.image_height = 32;
  c.image_width = 32;
  c.instruction_tokens = 2;
  c.instruction_dim = 4;
  c.nhist = 2;
  c.bounds_min = {-1, -1, 0};
  c.bounds_max = {1, 1, 2};
  const int64_t B = 1, L = 2, n_img = B * 2 * 3 * 32 * 32;
  static std::vector<float> rgb(static_cast<size_t>(n_img), 0.5f), pcd(static_cast<size_t>(n_img), 0.5f),
      instr(8, 0.1f), gripper = {0, 0, 1, 0, 0, 0, 1, 1, 0.5f, 0.5f, 1.5f, 1, 0, 0, 0, 0}, gt = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  runtime::PolicyInputs in;
  in.rgb = runtime::TensorSpan::of(rgb, {B, 2, 3, 32, 32});
  in.pcd = runtime::TensorSpan::of(pcd, {B, 2, 3, 32, 32});
  in.instruction = runtime::TensorSpan::of(instr, {B, 2, 4});
  in.curr_gripper = runtime::TensorSpan::of(gripper, {B, 2, 8});
  in.gt_matrix = runtime::TensorSpan::of(gt, {B, 4, 4});
  in.traj_len = L;
  runtime::EngineOptions limits;
  limits.max_batch = 2;
  limits.max_traj_len = 4;
  if (!runtime::validate_inputs(c, limits, in, {}).is_ok()) __builtin_trap();  // the baseline is valid

  const uint8_t which = data[0] % 5;
  auto parsed = parse_npy(std::string_view(reinterpret_cast<const char*>(data + 1), size - 1), "fuzz");
  if (!parsed.is_ok() || parsed.value().dtype != NpyDtype::kF32) return 0;
  const NpyArray& a = parsed.value();
  if (a.shape.empty() || a.shape.size() > 6) return 0;
  runtime::TensorSpan span;
  span.data = std::span<const float>(a.f32(), static_cast<size_t>(a.num_elements()));
  span.ndim = static_cast<int>(a.shape.size());
  for (size_t i = 0; i < a.shape.size(); ++i) span.shape[i] = a.shape[i];
  runtime::TensorSpan* slots[5] = {&in.rgb, &in.pcd, &in.instruction, &in.curr_gripper, &in.gt_matrix};
  *slots[which] = span;
  const Status st = runtime::validate_inputs(c, limits, in, {});
  if (!st.is_ok()) {
    if (st.message().empty()) __builtin_trap();
    return 0;
  }
  for (float v : span.data)
    if (!std::isfinite(v)) __builtin_trap();  // accepted data must be finite
  if (which == 3) {
    const runtime::WorkspaceBounds b = runtime::make_bounds(c.bounds_min, c.bounds_max);
    const int64_t gdim = span.dim(2);
    for (int64_t r = 0; r < span.dim(0) * span.dim(1); ++r) {
      float out[9];
      runtime::gripper_to_internal(span.data.data() + r * gdim, b, true, out);
      for (int i = 0; i < 3; ++i)
        if (!(out[i] >= -1.0001f && out[i] <= 1.0001f)) __builtin_trap();  // inside the workspace
      for (float v : out)
        if (!std::isfinite(v)) __builtin_trap();
    }
  }
  return 0;
}
