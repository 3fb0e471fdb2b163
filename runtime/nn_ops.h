// Layer-level operations on arena buffers, split across the WorkerPool.
//
// Activations are row-major token matrices (rows x F) or NCHW planes of one
// image. Every op splits its output rows / columns / heads between the
// threads and never a reduction, so the result is bit-identical for 1 or 2
// threads. None allocates, locks or fails: shapes were checked at prepare.
// Precision selects the GEMM: kAcc64 double accumulation (backbone / FPN
// convolutions, whose reference arithmetic, BN unfolded and oneDNN, cannot be
// replayed), kFmaK256 the reference BLAS's accumulation order (encoder
// attention: its features decide farthest point sampling), kF32 plain float
// accumulation (the head, the hot loop).
#pragma once

#include <cstdint>

#include "kernels/dispatch.h"
#include "runtime/model_weights.h"
#include "runtime/worker_pool.h"

namespace i2a::runtime {

enum class Precision : uint8_t { kF32, kAcc64, kFmaK256 };
kernels::GemmFn gemm_for(const kernels::KernelTable& k, Precision p);

// The softmax of attention(): kNormalised = softmax_rows (softmax.h, the
// encoder's), kDeferred = softmax_exp_rows (softmax_exp.h, the head's: the
// 1/sum is applied to the attention output rows).
enum class AttentionSoftmax : uint8_t { kNormalised, kDeferred };

// The opt-in bf16 copies of the packed Linear weights (bf16_weights.h):
// the bf16 panels of a LinearW sit at twice its float offset in the
// permanent section, so no LinearW needs a second pointer.
struct Bf16Weights {
  const float* f32_base = nullptr;      // the float32 packed weights (Buffers::packed)
  const uint16_t* bf16_base = nullptr;  // 2 x as many bf16 elements
  kernels::PackedGemmBf16 kernel;
  const uint16_t* of(const LinearW& w) const { return bf16_base + 2 * (w.packed - f32_base); }
};

struct OpContext {
  const kernels::KernelTable* k = nullptr;
  WorkerPool* pool = nullptr;
  Precision precision = Precision::kF32;
  AttentionSoftmax softmax = AttentionSoftmax::kNormalised;
  // With kDeferred: attention() runs each head through the table's fused
  // kernel (fused_attention.h: scores, softmax and values in one pass over a
  // tile of query rows, keys and values read in place) instead of the two
  // packed GEMMs around softmax_exp_rows. The same bits either way; only
  // for head dims up to 16 and unpacked keys / values (else the GEMM path).
  bool fused_attention = false;
  // Opt-in (EngineOptions::head_precision = kBf16, the head only): every
  // linear() runs the bf16 packed GEMM on these weights; nullptr = fp32.
  const Bf16Weights* bf16 = nullptr;
};

// Per-thread scratch of attention(): sized by attention_scratch_size().
struct AttentionScratch {
  float* kt[2] = {nullptr, nullptr};      // one head's keys, packed (panels over keys)
  float* vpad[2] = {nullptr, nullptr};    // one head's values, packed (narrow panels)
  float* scores[2] = {nullptr, nullptr};  // max_queries x max_keys, then max_queries 1/sum values
                                          // (the fused kernel's scratch on the fused path)
};
struct AttentionScratchSize {
  int64_t kt, vpad, scores;  // floats per thread
};
AttentionScratchSize attention_scratch_size(const kernels::KernelTable& k, int64_t head_dim, int64_t max_keys,
                                            int64_t max_scores, int64_t max_queries);

void gemm(const OpContext& ctx, const kernels::GemmArgs& g);

// Where part `part` of `parts` starts when n rows are split: the even split
// point moved to the nearest multiple of `align` (a GEMM's row tile), so
// that no part but the last ends in a partial tile (411 rows, tile 12: 204 +
// 207 instead of 205 + 206, each a 1- or 2-row tail). Any split gives the
// same bits; this one depends only on n, parts and align.
inline int64_t row_split(int64_t n, int part, int parts, int64_t align) {
  if (part <= 0) return 0;
  if (part >= parts) return n;
  const int64_t even = n * part / parts;
  const int64_t a = align > 1 ? align : 1;
  const int64_t snapped = (even + a / 2) / a * a;
  return snapped < n ? snapped : n;
}

// y (rows x out, row stride ldy) = act(x (rows x in, row stride ldx) W^T + b).
void linear(const OpContext& ctx, const LinearW& w, const float* x, int64_t ldx, int64_t rows, float* y,
            int64_t ldy, bool relu = false);
inline void linear(const OpContext& ctx, const LinearW& w, const float* x, int64_t rows, float* y,
                   bool relu = false) {
  linear(ctx, w, x, w.in, rows, y, w.out, relu);
}

void layernorm(const OpContext& ctx, const NormW& w, const float* x, int64_t rows, int64_t f, float* y);

// y = conv(x) + bias (+ ReLU). Precision kAcc64 (the exact path): im2col
// into `cols` (cin*k*k x Ho*Wo floats; 1x1 stride-1 convs read x directly)
// and the double-accumulating GEMM. Otherwise the implicit-GEMM kernel
// (fma_k256 contract, no column matrix): `cols` is then the per-thread panel
// scratch, conv_scratch_floats() floats.
void conv2d(const OpContext& ctx, const ConvW& w, const float* x, int64_t height, int64_t width,
            int64_t stride, int64_t pad, float* cols, float* y, bool relu);
int64_t conv_scratch_floats(const kernels::KernelTable& k);
void avgpool(const OpContext& ctx, const float* x, int64_t channels, int64_t height, int64_t width,
             int64_t s, float* y);

// Keys and values of one attention packed per head once (the head's
// hoisted cross-attention context, read by every denoising step): head h's
// keys at data + h * (k_floats + v_floats), its values k_floats later, in
// the layouts attention() packs them into itself.
struct PackedHeadsKV {
  const float* data = nullptr;
  int64_t k_floats = 0, v_floats = 0;  // per head
};
PackedHeadsKV packed_heads_kv_layout(const kernels::KernelTable& k, int64_t heads, int64_t s, int64_t f);
// Packs k (s rows, stride ldk) and v (stride ldv) into dst
// (heads * (k_floats + v_floats) floats of packed_heads_kv_layout).
void pack_heads_kv(const OpContext& ctx, int64_t heads, int64_t s, int64_t f, const float* k, int64_t ldk,
                   const float* v, int64_t ldv, float* dst);

// out (T x F, ld F) = concat_h softmax(q_h k_h^T) v_h for `heads` heads;
// q already scaled and rotated; k rows with stride ldk, v with stride ldv,
// or, when `packed` is given, its per-head panels (k and v are then unused).
void attention(const OpContext& ctx, int64_t heads, int64_t t, int64_t s, int64_t f, const float* q,
               int64_t ldq, const float* k, int64_t ldk, const float* v, int64_t ldv, float* out,
               const AttentionScratch& scratch, const PackedHeadsKV* packed = nullptr);

// Heads [h0, h1) of attention() on the fused path (OpContext::fused_attention),
// query rows [r0, r1) only, on the calling thread; scratch:
// kernels::fused_attention_scratch_floats(s) floats. Any split of heads or
// rows gives the same bits.
void fused_attention_rows(const kernels::KernelTable& kt, int64_t h0, int64_t h1, int64_t hd, int64_t r0, int64_t r1,
                          int64_t s, const float* q, int64_t ldq, const float* k, int64_t ldk, const float* v,
                          int64_t ldv, float* out, int64_t ldo, float* scratch);

// In-place rotary on rows x f (row stride ld) with per-row cos/sin (stride f).
void rotary(const OpContext& ctx, float* x, int64_t rows, int64_t f, int64_t ld, const float* cos,
            const float* sin);

// x (rows x f) *= scale (float32, PyTorch's `q * scaling`).
void scale_rows(float* x, int64_t rows, int64_t f, int64_t ld, float scale);
// y = x * (1 + scale) + shift, with scale|shift = mod (2F) shared by all rows.
void adaln_apply(const float* x, int64_t rows, int64_t f, const float* mod, float* y);
// y = x + z elementwise.
void add(const float* x, const float* z, int64_t n, float* y);
// y = silu(x) = x / (1 + exp(-x)).
void silu(const float* x, int64_t n, float* y);

}  // namespace i2a::runtime
