// TensorObserver: an optional hook that sees the intermediates of an
// inference under the official manifest's names (rgb_normalized,
// backbone_res{1..5}_cam0, fpn_res3, context_feats_pre_vl, instr_feats,
// curr_gripper_internal, gripper_feats, context_feats, context,
// adaln_gripper_feats, fps_indices, fps_feats, fps_pos, steps_timestep,
// steps_trajectory_in, steps_eps, steps_x0_{pos,rot}, steps_prev_{pos,rot},
// trajectory_final_internal, output_trajectory).
//
// A tensor may arrive in slices: each event carries the full shape (in the
// manifest's layout), the element offset of the slice and its contiguous
// data, valid only during the call. Observers may allocate and do I/O; the
// zero-allocation guarantee of Engine::infer holds for observer == nullptr.
#pragma once

#include <cstdint>
#include <span>
#include <string_view>

namespace i2a::runtime {

struct TensorEvent {
  std::string_view name;
  std::span<const int64_t> full_shape;
  int64_t offset = 0;         // elements into the full tensor
  const float* f32 = nullptr;  // exactly one of f32 / i64 is set
  const int64_t* i64 = nullptr;
  int64_t count = 0;
};

class TensorObserver {
 public:
  virtual ~TensorObserver() = default;
  virtual void on_tensor(const TensorEvent& event) = 0;
};

}  // namespace i2a::runtime
