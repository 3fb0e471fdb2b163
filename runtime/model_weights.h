// The policy's weights, bound by name (model_format/policy_layout.h) from a
// validated PolicyFile at prepare time.
//
// Convolution weights and all biases / norms point into the file mapping
// (read-only, 64-byte aligned, never copied). Linear weights are repacked
// once into the arena's permanent section in the panel layout of the kernel
// table's packed GEMM (kernels/gemm/packed_gemm.h, panel width nr); an
// attention's in_proj is packed as q (rows 0..F) and k|v (rows F..3F), so
// that each starts on a panel. Pointers stay valid for the Engine's lifetime.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/status.h"
#include "model_format/policy_file.h"

namespace i2a::runtime {

struct LinearW {
  const float* packed = nullptr;  // W^T in panels of nr (pack_b_from_rows)
  const float* bias = nullptr;    // out, may be nullptr
  int64_t in = 0, out = 0;
};

struct ConvW {
  const float* w = nullptr;  // (cout, cin, k, k) = cout x (cin k k)
  const float* bias = nullptr;
  int64_t cout = 0, cin = 0, k = 1;
};

struct NormW {
  const float* gamma = nullptr;
  const float* beta = nullptr;
};

struct MhaW {
  LinearW q, kv, out;  // kv: k and v side by side (2F columns)
};

struct AttnLayerW {  // RelativeCrossAttentionLayer
  MhaW mha;
  NormW norm;
  bool adaln = false;
  LinearW modulation;  // F -> 2F (scale | shift)
};

struct FfwLayerW {  // FeedforwardLayer
  LinearW linear1, linear2;
  NormW norm;
  bool adaln = false;
  LinearW modulation;
};

struct AttnModuleW {  // FFWRelative{Cross,Self}AttentionModule
  std::vector<AttnLayerW> attn;
  std::vector<FfwLayerW> ffw;
};

struct ParallelLayerW {  // ParallelAttentionLayer, cross_attention1 only
  MhaW mha;
  NormW norm12;
  bool ffn = false;
  LinearW ffn0, ffn3;
  NormW norm122;
};

struct BottleneckW {
  ConvW conv1, conv2, conv3;
  bool has_downsample = false;
  ConvW downsample;
  int64_t stride = 1;
};

struct ModelWeights {
  // Backbone (BN folded) and FPN level res3.
  ConvW stem1, stem2, stem3;
  std::vector<BottleneckW> blocks;
  ConvW fpn_inner2, fpn_inner3, fpn_inner4, fpn_layer2;
  // Encoder.
  const float* curr_gripper_embed = nullptr;  // nhist x F
  AttnModuleW gripper_context;
  LinearW instruction_encoder;
  std::vector<ParallelLayerW> vl_attention;
  LinearW transform_enc0, transform_enc2, transform_len_agg;
  LinearW transform_vec0, transform_vec2;  // the vector-token variants only

  // Head.
  LinearW traj_encoder, time_emb1, time_emb3, gripper_emb0, gripper_emb2;
  LinearW goal_anchor_encoder;  // (F, 3 nhist), the goal-anchor variant only
  std::vector<ParallelLayerW> traj_lang;
  AttnModuleW cross_attn, self_attn, rotation_attn, position_attn;
  LinearW rotation_proj, rotation_pred0, rotation_pred2;
  LinearW position_proj, position_pred0, position_pred2;
  LinearW openess_pred0, openess_pred2;
  // Noise schedules (T).
  const float* position_alphas_cumprod = nullptr;
  const float* rotation_alphas_cumprod = nullptr;
};

// Binds every tensor; linear weights get pack jobs. Errors name the tensor.
class WeightBinder {
 public:
  // nr: panel width of the packed GEMM the weights will be used with.
  WeightBinder(const model_format::PolicyFile& file, int64_t nr) : file_(file), nr_(nr) {}
  Status bind(ModelWeights* w);
  // Floats of packed storage needed (call after bind).
  int64_t packed_floats() const { return packed_floats_; }
  // Writes the packed weights into `storage` (packed_floats() floats) and
  // points the LinearW entries at it.
  void pack(float* storage);

 private:
  struct PackJob {
    std::string name;            // tensor (out x in, row-major)
    int64_t row_begin = 0;       // first output row packed
    int64_t rows = 0, cols = 0;  // rows packed, in
    int64_t offset = 0;          // floats into storage
    LinearW* target = nullptr;
  };
  void add_job(const std::string& name, int64_t row_begin, int64_t rows, int64_t cols, LinearW* target);
  Result<const model_format::TensorView*> tensor(const std::string& name, std::vector<uint64_t> shape);
  Status linear(const std::string& prefix, int64_t out, int64_t in, bool bias, LinearW* w);
  Status conv(const std::string& prefix, int64_t out, int64_t in, int64_t k, ConvW* w);
  Status norm(const std::string& prefix, int64_t f, NormW* w);
  Status mha(const std::string& prefix, int64_t f, MhaW* w);
  Status attn_module(const std::string& prefix, int64_t f, uint32_t layers, bool adaln, AttnModuleW* m);
  Status parallel(const std::string& prefix, int64_t f, uint32_t layers, bool ffn,
                  std::vector<ParallelLayerW>* out);

  const model_format::PolicyFile& file_;
  int64_t nr_ = 1;
  std::vector<PackJob> jobs_;
  int64_t packed_floats_ = 0;
};

}  // namespace i2a::runtime
