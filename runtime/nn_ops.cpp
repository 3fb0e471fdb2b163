#include "runtime/nn_ops.h"

#include <algorithm>
#include <cmath>

namespace i2a::runtime {
namespace {

// Work below this many multiply-adds is not worth a thread handoff.
constexpr int64_t kParallelMacs = 1 << 15;

template <typename F>
void parallel_rows(const OpContext& ctx, int64_t rows, int64_t cost_per_row, F&& fn) {
  if (ctx.pool == nullptr || ctx.pool->threads() == 1 || rows < 2 || rows * cost_per_row < kParallelMacs) {
    fn(int64_t{0}, rows);
    return;
  }
  auto task = [&](int part, int parts) {
    const int64_t begin = rows * part / parts;
    const int64_t end = rows * (part + 1) / parts;
    fn(begin, end);
  };
  ctx.pool->run(task);
}

}  // namespace

kernels::GemmFn gemm_for(const kernels::KernelTable& k, Precision p) {
  switch (p) {
    case Precision::kAcc64: return k.gemm_f32_acc64;
    case Precision::kFmaK256: return k.gemm_f32_fma_k256;
    case Precision::kF32: break;
  }
  return k.gemm_f32;
}

AttentionScratchSize attention_scratch_size(const kernels::KernelTable& k, int64_t head_dim, int64_t max_keys,
                                            int64_t max_scores, int64_t max_queries) {
  return {kernels::packed_b_floats(head_dim, max_keys, k.gemm_packed.nr),
          kernels::packed_b_floats(max_keys, head_dim, k.gemm_packed_narrow.nr),
          std::max(max_scores + max_queries, kernels::fused_attention_scratch_floats(max_keys))};
}

// Kernel: kernels::PackedGemm or PackedGemmBf16 (the same split rules).
template <class Kernel, class Args>
void packed_gemm(const OpContext& ctx, const Kernel& kernel, const Args& g) {
  const int64_t macs = g.M * g.N * g.K;
  if (ctx.pool == nullptr || ctx.pool->threads() == 1 || macs < kParallelMacs) {
    kernel.fn(g, {0, g.M, 0, g.N});
    return;
  }
  // Split rows, or columns at a panel boundary when there are few rows
  // (each element's arithmetic does not depend on the split).
  const int64_t panels = (g.N + kernel.nr - 1) / kernel.nr;
  auto task = [&](int part, int parts) {
    if (g.M >= 8 * parts || panels < parts) {
      const int64_t m0 = row_split(g.M, part, parts, kernel.mr), m1 = row_split(g.M, part + 1, parts, kernel.mr);
      kernel.fn(g, {m0, m1, 0, g.N});
    } else {
      const int64_t p0 = panels * part / parts, p1 = panels * (part + 1) / parts;
      kernel.fn(g, {0, g.M, p0 * kernel.nr, std::min(p1 * kernel.nr, g.N)});
    }
  };
  ctx.pool->run(task);
}

void gemm(const OpContext& ctx, const kernels::GemmArgs& g) {
  const kernels::GemmFn fn = gemm_for(*ctx.k, ctx.precision);
  const int64_t macs = g.M * g.N * g.K;
  if (ctx.pool == nullptr || ctx.pool->threads() == 1 || macs < kParallelMacs) {
    fn(g, {0, g.M, 0, g.N});
    return;
  }
  // Split the larger output dimension at a multiple of the register block.
  auto task = [&](int part, int parts) {
    if (g.M >= g.N) {
      const int64_t blocks = (g.M + 3) / 4;
      const int64_t b0 = blocks * part / parts, b1 = blocks * (part + 1) / parts;
      fn(g, {b0 * 4, std::min(b1 * 4, g.M), 0, g.N});
    } else {
      const int64_t blocks = (g.N + 7) / 8;
      const int64_t b0 = blocks * part / parts, b1 = blocks * (part + 1) / parts;
      fn(g, {0, g.M, b0 * 8, std::min(b1 * 8, g.N)});
    }
  };
  ctx.pool->run(task);
}

void linear(const OpContext& ctx, const LinearW& w, const float* x, int64_t ldx, int64_t rows, float* y,
            int64_t ldy, bool relu) {
  if (ctx.bf16 != nullptr) {  // the opt-in bf16 mode (dp2_k256 contract, packed_gemm_bf16.h)
    kernels::PackedGemmBf16Args g;
    g.M = rows;
    g.N = w.out;
    g.K = w.in;
    g.a = x;
    g.lda = ldx;
    g.bp = ctx.bf16->of(w);
    g.c = y;
    g.ldc = ldy;
    g.bias_n = w.bias;
    g.relu = relu;
    packed_gemm(ctx, ctx.bf16->kernel, g);
    return;
  }
  // Every Linear is of the fma_k256 contract (the reference BLAS's order).
  kernels::PackedGemmArgs g;
  g.M = rows;
  g.N = w.out;
  g.K = w.in;
  g.a = x;
  g.lda = ldx;
  g.bp = w.packed;
  g.c = y;
  g.ldc = ldy;
  g.bias_n = w.bias;
  g.relu = relu;
  packed_gemm(ctx, ctx.k->gemm_packed, g);
}

void layernorm(const OpContext& ctx, const NormW& w, const float* x, int64_t rows, int64_t f, float* y) {
  parallel_rows(ctx, rows, f * 4, [&](int64_t r0, int64_t r1) {
    ctx.k->layernorm(x, f, w.gamma, w.beta, 1e-5f, y, r0, r1);
  });
}

int64_t conv_scratch_floats(const kernels::KernelTable& k) { return 2 * kernels::conv_panel_floats(k.conv_implicit.nr); }

namespace {

void conv2d_implicit(const OpContext& ctx, const ConvW& w, const kernels::ConvGeometry& geo, const float* x,
                     float* scratch, float* y, bool relu) {
  const kernels::ConvGemm& kernel = ctx.k->conv_implicit;
  kernels::ConvGemmArgs g;
  g.w = w.w;
  g.bias = w.bias;
  g.cout = w.cout;
  g.geo = geo;
  g.x = x;
  g.y = y;
  g.relu = relu;
  const int64_t P = geo.out_height() * geo.out_width();
  const int64_t macs = w.cout * P * w.cin * w.k * w.k;
  if (ctx.pool == nullptr || ctx.pool->threads() == 1 || macs < kParallelMacs) {
    kernel.fn(g, {0, w.cout, 0, P}, scratch);
    return;
  }
  // Split pixels at a panel boundary (each part packs its own panels), or
  // the output channels when there is one panel.
  const int64_t panels = (P + kernel.nr - 1) / kernel.nr;
  auto task = [&](int part, int parts) {
    float* panel = scratch + part * kernels::conv_panel_floats(kernel.nr);
    if (panels >= parts) {
      const int64_t p0 = panels * part / parts, p1 = panels * (part + 1) / parts;
      kernel.fn(g, {0, w.cout, p0 * kernel.nr, std::min(p1 * kernel.nr, P)}, panel);
    } else {
      kernel.fn(g, {w.cout * part / parts, w.cout * (part + 1) / parts, 0, P}, panel);
    }
  };
  ctx.pool->run(task);
}

}  // namespace

void conv2d(const OpContext& ctx, const ConvW& w, const float* x, int64_t height, int64_t width,
            int64_t stride, int64_t pad, float* cols, float* y, bool relu) {
  kernels::ConvGeometry geo{w.cin, height, width, w.k, stride, pad};
  if (ctx.precision != Precision::kAcc64) {
    conv2d_implicit(ctx, w, geo, x, cols, y, relu);
    return;
  }
  const int64_t ho = geo.out_height(), wo = geo.out_width();
  const float* b = x;
  if (!(w.k == 1 && stride == 1 && pad == 0)) {
    const int64_t rows = w.cin * w.k * w.k;
    parallel_rows(ctx, rows, ho * wo, [&](int64_t r0, int64_t r1) { ctx.k->im2col(x, geo, cols, r0, r1); });
    b = cols;
  }
  kernels::GemmArgs g;
  g.M = w.cout;
  g.N = ho * wo;
  g.K = w.cin * w.k * w.k;
  g.a = w.w;
  g.lda = g.K;
  g.b = b;
  g.ldb = ho * wo;
  g.c = y;
  g.ldc = ho * wo;
  g.bias_m = w.bias;
  g.relu = relu;
  gemm(ctx, g);
}

void avgpool(const OpContext& ctx, const float* x, int64_t channels, int64_t height, int64_t width,
             int64_t s, float* y) {
  parallel_rows(ctx, channels, height * width, [&](int64_t c0, int64_t c1) {
    ctx.k->avgpool(x, channels, height, width, s, y, c0, c1);
  });
}

PackedHeadsKV packed_heads_kv_layout(const kernels::KernelTable& k, int64_t heads, int64_t s, int64_t f) {
  const int64_t hd = f / heads;
  return {nullptr, kernels::packed_b_floats(hd, s, k.gemm_packed.nr),
          kernels::packed_b_floats(s, hd, k.gemm_packed_narrow.nr)};
}

void pack_heads_kv(const OpContext& ctx, int64_t heads, int64_t s, int64_t f, const float* k, int64_t ldk,
                   const float* v, int64_t ldv, float* dst) {
  const int64_t hd = f / heads;
  const PackedHeadsKV layout = packed_heads_kv_layout(*ctx.k, heads, s, f);
  for (int64_t h = 0; h < heads; ++h) {
    float* kp = dst + h * (layout.k_floats + layout.v_floats);
    kernels::pack_b_from_rows(k + h * hd, ldk, s, hd, ctx.k->gemm_packed.nr, kp);
    kernels::pack_b_from_cols(v + h * hd, ldv, s, hd, ctx.k->gemm_packed_narrow.nr, kp + layout.k_floats);
  }
}

void fused_attention_rows(const kernels::KernelTable& kt, int64_t h0, int64_t h1, int64_t hd, int64_t r0, int64_t r1,
                          int64_t s, const float* q, int64_t ldq, const float* k, int64_t ldk, const float* v,
                          int64_t ldv, float* out, int64_t ldo, float* scratch) {
  for (int64_t h = h0; h < h1; ++h) {
    kernels::FusedAttentionArgs a;
    a.rows = r1;
    a.keys = s;
    a.head_dim = hd;
    a.q = q + h * hd;
    a.ldq = ldq;
    a.k = k + h * hd;
    a.ldk = ldk;
    a.v = v + h * hd;
    a.ldv = ldv;
    a.out = out + h * hd;
    a.ldo = ldo;
    kt.attention_fused.fn(a, r0, r1, scratch);
  }
}

namespace {

// attention() on the fused path: per head, the fused kernel over all query
// rows; heads split between the threads as on the GEMM path.
void fused_attention(const OpContext& ctx, int64_t heads, int64_t t, int64_t s, int64_t hd, const float* q,
                     int64_t ldq, const float* k, int64_t ldk, const float* v, int64_t ldv, float* out, int64_t ldo,
                     const AttentionScratch& scratch) {
  auto one_head = [&](int64_t h, int slot) {
    fused_attention_rows(*ctx.k, h, h + 1, hd, 0, t, s, q, ldq, k, ldk, v, ldv, out, ldo, scratch.scores[slot]);
  };
  if (ctx.pool == nullptr || ctx.pool->threads() == 1 || t * s * hd * heads < kParallelMacs) {
    for (int64_t h = 0; h < heads; ++h) one_head(h, 0);
    return;
  }
  auto task = [&](int part, int parts) {
    for (int64_t h = part; h < heads; h += parts) one_head(h, part);
  };
  ctx.pool->run(task);
}

}  // namespace

void attention(const OpContext& ctx, int64_t heads, int64_t t, int64_t s, int64_t f, const float* q,
               int64_t ldq, const float* k, int64_t ldk, const float* v, int64_t ldv, float* out,
               const AttentionScratch& scratch, const PackedHeadsKV* packed) {
  // Per head: scores = q_h k_h^T (fma_k256 over the head dim), softmax rows,
  // out_h = P v_h (fma_k256 over the keys), both packed GEMMs with the
  // head's keys / values packed once per call; the same per-element
  // arithmetic as the unpacked fma_k256 GEMM.
  const int64_t hd = f / heads;
  if (ctx.fused_attention && ctx.softmax == AttentionSoftmax::kDeferred && packed == nullptr &&
      hd <= kernels::kFusedAttentionMaxHeadDim) {
    fused_attention(ctx, heads, t, s, hd, q, ldq, k, ldk, v, ldv, out, f, scratch);
    return;
  }
  const kernels::PackedGemm& wide = ctx.k->gemm_packed;
  const kernels::PackedGemm& narrow = ctx.k->gemm_packed_narrow;
  auto one_head = [&](int64_t h, int slot) {
    const float* kp = nullptr;
    const float* vp = nullptr;
    float* sc = scratch.scores[slot];
    if (packed != nullptr) {
      kp = packed->data + h * (packed->k_floats + packed->v_floats);
      vp = kp + packed->k_floats;
    } else {
      kernels::pack_b_from_rows(k + h * hd, ldk, s, hd, wide.nr, scratch.kt[slot]);
      kernels::pack_b_from_cols(v + h * hd, ldv, s, hd, narrow.nr, scratch.vpad[slot]);
      kp = scratch.kt[slot];
      vp = scratch.vpad[slot];
    }
    kernels::PackedGemmArgs g;
    g.M = t;
    g.N = s;
    g.K = hd;
    g.a = q + h * hd;
    g.lda = ldq;
    g.bp = kp;
    g.c = sc;
    g.ldc = s;
    wide.fn(g, {0, t, 0, s});
    float* inv_sum = sc + t * s;
    if (ctx.softmax == AttentionSoftmax::kDeferred) {
      ctx.k->softmax_exp_rows(sc, s, s, 0, t, inv_sum);
    } else {
      ctx.k->softmax_rows(sc, s, s, 0, t);
    }
    kernels::PackedGemmArgs p;
    p.M = t;
    p.N = hd;
    p.K = s;
    p.a = sc;
    p.lda = s;
    p.bp = vp;
    p.c = out + h * hd;
    p.ldc = f;
    narrow.fn(p, {0, t, 0, hd});
    if (ctx.softmax == AttentionSoftmax::kDeferred) {
      for (int64_t r = 0; r < t; ++r) {
        float* o = out + r * f + h * hd;
        for (int64_t i = 0; i < hd; ++i) o[i] *= inv_sum[r];
      }
    }
  };
  if (ctx.pool == nullptr || ctx.pool->threads() == 1 || t * s * hd * heads < kParallelMacs) {
    for (int64_t h = 0; h < heads; ++h) one_head(h, 0);
    return;
  }
  auto task = [&](int part, int parts) {
    for (int64_t h = part; h < heads; h += parts) one_head(h, part);
  };
  ctx.pool->run(task);
}

void rotary(const OpContext& ctx, float* x, int64_t rows, int64_t f, int64_t ld, const float* cos,
            const float* sin) {
  parallel_rows(ctx, rows, f, [&](int64_t r0, int64_t r1) { ctx.k->rotary_apply(x, f, ld, cos, sin, r0, r1); });
}

void scale_rows(float* x, int64_t rows, int64_t f, int64_t ld, float scale) {
  for (int64_t r = 0; r < rows; ++r)
    for (int64_t i = 0; i < f; ++i) x[r * ld + i] *= scale;
}

void adaln_apply(const float* x, int64_t rows, int64_t f, const float* mod, float* y) {
  const float* scale = mod;
  const float* shift = mod + f;
  for (int64_t r = 0; r < rows; ++r)
    for (int64_t i = 0; i < f; ++i) {
      const float s1 = 1.0f + scale[i];
      const float m = x[r * f + i] * s1;
      y[r * f + i] = m + shift[i];
    }
}

void add(const float* x, const float* z, int64_t n, float* y) {
  for (int64_t i = 0; i < n; ++i) y[i] = x[i] + z[i];
}

void silu(const float* x, int64_t n, float* y) {
  for (int64_t i = 0; i < n; ++i) y[i] = x[i] / (1.0f + std::exp(-x[i]));
}

}  // namespace i2a::runtime
