#include "runtime/attention_layers.h"

#include <cmath>

#include "kernels/attention/fused_attention.h"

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

bool layer_split_applies(const OpContext& ctx, int64_t heads, int64_t f) {
  return ctx.fused_attention && ctx.softmax == AttentionSoftmax::kDeferred && ctx.pool != nullptr &&
         ctx.pool->threads() == 2 && f / heads <= kernels::kFusedAttentionMaxHeadDim;
}

void self_attention_ffw_layer_split(const OpContext& ctx, int64_t heads, int64_t f, const AttnLayerW& wa,
                                    const FfwLayerW& wf, float* x, int64_t rows, int64_t t_out,
                                    const float* mod_attn, const float* mod_ffw, RotaryCodes codes,
                                    const LayerScratch& sc) {
  const kernels::KernelTable& kt = *ctx.k;
  OpContext one = ctx;  // each part's ops on its own thread
  one.pool = nullptr;
  const int64_t hd = f / heads;
  const float scaling = query_scaling(hd);
  const int64_t mr = kt.gemm_packed.mr;
  auto project = [&](int part, int parts) {
    const int64_t q0 = row_split(t_out, part, parts, mr), q1 = row_split(t_out, part + 1, parts, mr);
    const int64_t k0 = row_split(rows, part, parts, mr), k1 = row_split(rows, part + 1, parts, mr);
    if (q1 > q0) {
      const float* q_in = x + q0 * f;
      if (wa.adaln && mod_attn != nullptr) {
        adaln_apply(x + q0 * f, q1 - q0, f, mod_attn, sc.qin + q0 * f);
        q_in = sc.qin + q0 * f;
      }
      linear(one, wa.mha.q, q_in, f, q1 - q0, sc.q + q0 * f, f);
      scale_rows(sc.q + q0 * f, q1 - q0, f, f, scaling);
      if (codes.cos != nullptr) kt.rotary_apply(sc.q, f, f, codes.cos, codes.sin, q0, q1);
    }
    if (k1 > k0) {
      linear(one, wa.mha.kv, x + k0 * f, f, k1 - k0, sc.kv + k0 * 2 * f, 2 * f);
      if (codes.cos != nullptr) kt.rotary_apply(sc.kv, f, 2 * f, codes.cos, codes.sin, k0, k1);
    }
  };
  ctx.pool->run(project);
  auto finish = [&](int part, int parts) {
    const int64_t q0 = row_split(t_out, part, parts, mr), q1 = row_split(t_out, part + 1, parts, mr), n = q1 - q0;
    if (n == 0) return;
    float* xr = x + q0 * f;
    float* a = sc.a + q0 * f;
    fused_attention_rows(kt, 0, heads, hd, q0, q1, rows, sc.q, f, sc.kv, 2 * f, sc.kv + f, 2 * f, sc.o, f,
                         sc.attn.scores[part]);
    linear(one, wa.mha.out, sc.o + q0 * f, f, n, a, f);
    add(xr, a, n * f, a);
    layernorm(one, wa.norm, a, n, f, xr);
    const float* xin = xr;
    if (wf.adaln && mod_ffw != nullptr) {
      adaln_apply(xr, n, f, mod_ffw, sc.qin + q0 * f);
      xin = sc.qin + q0 * f;
    }
    linear(one, wf.linear1, xin, f, n, sc.hid + q0 * f, f, /*relu=*/true);
    linear(one, wf.linear2, sc.hid + q0 * f, f, n, a, f);
    add(xin, a, n * f, a);
    layernorm(one, wf.norm, a, n, f, xr);
  };
  ctx.pool->run(finish);
}

}  // namespace i2a::runtime
