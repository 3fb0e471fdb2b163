// The policy's attention building blocks (policy doc §6) for ONE batch item,
// eval mode (no dropout). Token matrices are rows x F, row-major.
//
// cross_attention_layer = RelativeCrossAttentionLayer: q_in = AdaLN(x, mod)
//   or x; out = LayerNorm(x + MHA(q_in, key = value, value, rotary)); only the
//   first `t_out` query rows are computed (rows of the last layer that nobody
//   reads are skipped; each row's arithmetic is unchanged). Keys/values come
//   from `value` (S rows) or, when `kv_pre` is given, from a hoisted
//   projection [k (rotary applied) | v] packed per head (pack_heads_kv).
// ffw_layer = FeedforwardLayer: x' = AdaLN(x) or x; LayerNorm(x' + L2(ReLU(L1(x')))).
// parallel_layer = ParallelAttentionLayer (language, post-norm, no rotary):
//   seq1 = LN12(seq1 + MHA(seq1 + sem_pos, key = value = seq2)); with FFN,
//   seq1 = LN122(seq1 + Lin(ReLU(Lin(seq1)))).
#pragma once

#include <cstdint>

#include "runtime/model_weights.h"
#include "runtime/nn_ops.h"

namespace i2a::runtime {

struct LayerScratch {
  float* qin = nullptr;  // rows x F
  float* q = nullptr;    // rows x F
  float* kv = nullptr;   // keys x 2F
  float* o = nullptr;    // rows x F
  float* a = nullptr;    // rows x F
  float* hid = nullptr;  // rows x 4F (FFN hidden)
  AttentionScratch attn;
};

struct RotaryCodes {
  const float* cos = nullptr;  // rows x F
  const float* sin = nullptr;
};

void cross_attention_layer(const OpContext& ctx, int64_t heads, int64_t f, const AttnLayerW& w,
                           const float* x, int64_t t_out, const float* value, int64_t s,
                           const float* mod, RotaryCodes q_codes, RotaryCodes k_codes,
                           const PackedHeadsKV* kv_pre, float* y, const LayerScratch& scratch);

void ffw_layer(const OpContext& ctx, int64_t f, const FfwLayerW& w, const float* x, int64_t rows,
               const float* mod, float* y, const LayerScratch& scratch);

// seq1 (t x F) is updated in place. kv_pre: hoisted [k | v] of seq2 (stride 2F) or nullptr.
void parallel_layer(const OpContext& ctx, int64_t heads, int64_t f, const ParallelLayerW& w, float* seq1,
                    int64_t t, const float* seq2, int64_t s, const float* sem_pos, const float* kv_pre,
                    const LayerScratch& scratch);

// A self-attention layer (queries, keys and values from x, `rows` tokens,
// the first t_out outputs computed) and the feed-forward layer after it, as
// cross_attention_layer(x, value = x) then ffw_layer on t_out rows do, for
// two threads in two handoffs instead of one per op: (1) each part projects
// its share of the query rows and of the key / value rows; (2) each part
// runs the attention (fused kernel), output projection, residual,
// LayerNorm and the whole feed-forward layer on its share of the query
// rows, all of it row-local once the keys and values exist. Each element is
// computed by the op-by-op path's operations, so the bits are the same.
// mod_attn / mod_ffw: the two layers' AdaLN modulations (2F each) or null.
// Only where layer_split_applies().
bool layer_split_applies(const OpContext& ctx, int64_t heads, int64_t f);
void self_attention_ffw_layer_split(const OpContext& ctx, int64_t heads, int64_t f, const AttnLayerW& wa,
                                    const FfwLayerW& wf, float* x, int64_t rows, int64_t t_out,
                                    const float* mod_attn, const float* mod_ffw, RotaryCodes codes,
                                    const LayerScratch& scratch);

// [k | v] (s x 2F) of `value` with rotary on k (codes may be null).
void project_kv(const OpContext& ctx, int64_t f, const MhaW& w, const float* value, int64_t s,
                RotaryCodes k_codes, float* kv);

// float32(head_dim ** -0.5), the reference's query scaling.
float query_scaling(int64_t head_dim);

}  // namespace i2a::runtime
