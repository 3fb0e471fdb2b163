#include "runtime/attention_layers.h"

#include <cmath>

namespace i2a::runtime {

float query_scaling(int64_t head_dim) {
  return static_cast<float>(std::pow(static_cast<double>(head_dim), -0.5));
}

void project_kv(const OpContext& ctx, int64_t f, const MhaW& w, const float* value, int64_t s,
                RotaryCodes k_codes, float* kv) {
  linear(ctx, w.kv, value, f, s, kv, 2 * f);
  if (k_codes.cos != nullptr) rotary(ctx, kv, s, f, 2 * f, k_codes.cos, k_codes.sin);
}

void cross_attention_layer(const OpContext& ctx, int64_t heads, int64_t f, const AttnLayerW& w,
                           const float* x, int64_t t_out, const float* value, int64_t s,
                           const float* mod, RotaryCodes q_codes, RotaryCodes k_codes,
                           const PackedHeadsKV* kv_pre, float* y, const LayerScratch& sc) {
  const float* q_in = x;
  if (w.adaln && mod != nullptr) {
    adaln_apply(x, t_out, f, mod, sc.qin);
    q_in = sc.qin;
  }
  linear(ctx, w.mha.q, q_in, f, t_out, sc.q, f);
  scale_rows(sc.q, t_out, f, f, query_scaling(f / heads));
  if (q_codes.cos != nullptr) rotary(ctx, sc.q, t_out, f, f, q_codes.cos, q_codes.sin);
  if (kv_pre != nullptr) {
    attention(ctx, heads, t_out, s, f, sc.q, f, nullptr, 0, nullptr, 0, sc.o, sc.attn, kv_pre);
  } else {
    project_kv(ctx, f, w.mha, value, s, k_codes, sc.kv);
    attention(ctx, heads, t_out, s, f, sc.q, f, sc.kv, 2 * f, sc.kv + f, 2 * f, sc.o, sc.attn);
  }
  linear(ctx, w.mha.out, sc.o, f, t_out, sc.a, f);
  add(x, sc.a, t_out * f, sc.a);
  layernorm(ctx, w.norm, sc.a, t_out, f, y);
}

void ffw_layer(const OpContext& ctx, int64_t f, const FfwLayerW& w, const float* x, int64_t rows,
               const float* mod, float* y, const LayerScratch& sc) {
  const float* xin = x;
  if (w.adaln && mod != nullptr) {
    adaln_apply(x, rows, f, mod, sc.qin);
    xin = sc.qin;
  }
  linear(ctx, w.linear1, xin, f, rows, sc.hid, f, /*relu=*/true);
  linear(ctx, w.linear2, sc.hid, f, rows, sc.a, f);
  add(xin, sc.a, rows * f, sc.a);
  layernorm(ctx, w.norm, sc.a, rows, f, y);
}

void parallel_layer(const OpContext& ctx, int64_t heads, int64_t f, const ParallelLayerW& w, float* seq1,
                    int64_t t, const float* seq2, int64_t s, const float* sem_pos, const float* kv_pre,
                    const LayerScratch& sc) {
  const float* q_in = seq1;
  if (sem_pos != nullptr) {
    add(seq1, sem_pos, t * f, sc.qin);
    q_in = sc.qin;
  }
  linear(ctx, w.mha.q, q_in, f, t, sc.q, f);
  scale_rows(sc.q, t, f, f, query_scaling(f / heads));
  const float* kv = kv_pre;
  if (kv == nullptr) {
    project_kv(ctx, f, w.mha, seq2, s, RotaryCodes{}, sc.kv);
    kv = sc.kv;
  }
  attention(ctx, heads, t, s, f, sc.q, f, kv, 2 * f, kv + f, 2 * f, sc.o, sc.attn);
  linear(ctx, w.mha.out, sc.o, f, t, sc.a, f);
  add(seq1, sc.a, t * f, sc.a);
  layernorm(ctx, w.norm12, sc.a, t, f, seq1);
  if (w.ffn) {
    linear(ctx, w.ffn0, seq1, f, t, sc.hid, 4 * f, /*relu=*/true);
    linear(ctx, w.ffn3, sc.hid, 4 * f, t, sc.a, f);
    add(seq1, sc.a, t * f, sc.a);
    layernorm(ctx, w.norm122, sc.a, t, f, seq1);
  }
}

}  // namespace i2a::runtime
