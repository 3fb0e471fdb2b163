// Scalar reference GEMM (see gemm.h for the arithmetic contract).
//
// Plain C++ loops, register-blocked MR x NR. The float kernel keeps its
// 4 x 8 accumulator tile in GCC/Clang generic 4-lane vectors (no ISA
// intrinsics: SSE2 on x86-64, NEON on ARM): each lane is its own sequential
// k-sum of rounded products (-ffp-contract=off forbids FMA), so blocked,
// edge and any-thread-split results are bit-identical to the plain loop.
#include <algorithm>
#include <type_traits>

#include "kernels/gemm/gemm.h"

namespace i2a::kernels {
namespace {

template <typename Acc>
inline float finish(Acc acc, int64_t m, int64_t n, const GemmArgs& g) {
  if (g.bias_n != nullptr) acc += static_cast<Acc>(g.bias_n[n]);
  else if (g.bias_m != nullptr) acc += static_cast<Acc>(g.bias_m[m]);
  float v = static_cast<float>(acc);
  if (g.relu && v < 0.0f) v = 0.0f;  // NaN passes through, as in torch
  return v;
}

template <typename Acc, int MR, int NR>
inline void block(const GemmArgs& g, int64_t m0, int64_t n0) {
  Acc acc[MR][NR] = {};
  const float* a = g.a + m0 * g.lda;
  const float* b = g.b + n0;
  for (int64_t k = 0; k < g.K; ++k) {
    const float* brow = b + k * g.ldb;
    Acc bv[NR];
    for (int j = 0; j < NR; ++j) bv[j] = static_cast<Acc>(brow[j]);
    for (int i = 0; i < MR; ++i) {
      const Acc av = static_cast<Acc>(a[i * g.lda + k]);
      for (int j = 0; j < NR; ++j) acc[i][j] += av * bv[j];
    }
  }
  for (int i = 0; i < MR; ++i) {
    float* c = g.c + (m0 + i) * g.ldc + n0;
    for (int j = 0; j < NR; ++j) c[j] = finish(acc[i][j], m0 + i, n0 + j, g);
  }
}

template <typename Acc>
inline void single(const GemmArgs& g, int64_t m, int64_t n) {
  Acc acc = 0;
  const float* a = g.a + m * g.lda;
  const float* b = g.b + n;
  for (int64_t k = 0; k < g.K; ++k) acc += static_cast<Acc>(a[k]) * static_cast<Acc>(b[k * g.ldb]);
  g.c[m * g.ldc + n] = finish(acc, m, n, g);
}

using v4f = float __attribute__((vector_size(16)));

inline v4f load4(const float* p) {
  v4f v;
  __builtin_memcpy(&v, p, sizeof(v));
  return v;
}

// 4 x 8 float tile: 8 vector accumulators.
inline void block_f32_4x8(const GemmArgs& g, int64_t m0, int64_t n0) {
  v4f acc[4][2] = {};
  const float* a0 = g.a + m0 * g.lda;
  const float* a1 = a0 + g.lda;
  const float* a2 = a1 + g.lda;
  const float* a3 = a2 + g.lda;
  const float* b = g.b + n0;
  for (int64_t k = 0; k < g.K; ++k) {
    const v4f b0 = load4(b + k * g.ldb);
    const v4f b1 = load4(b + k * g.ldb + 4);
    const v4f x0 = {a0[k], a0[k], a0[k], a0[k]};
    const v4f x1 = {a1[k], a1[k], a1[k], a1[k]};
    const v4f x2 = {a2[k], a2[k], a2[k], a2[k]};
    const v4f x3 = {a3[k], a3[k], a3[k], a3[k]};
    acc[0][0] += x0 * b0;
    acc[0][1] += x0 * b1;
    acc[1][0] += x1 * b0;
    acc[1][1] += x1 * b1;
    acc[2][0] += x2 * b0;
    acc[2][1] += x2 * b1;
    acc[3][0] += x3 * b0;
    acc[3][1] += x3 * b1;
  }
  for (int i = 0; i < 4; ++i) {
    float* c = g.c + (m0 + i) * g.ldc + n0;
    for (int j = 0; j < 8; ++j) c[j] = finish(acc[i][j / 4][j % 4], m0 + i, n0 + j, g);
  }
}

// 1 x 8 float tile.
inline void block_f32_1x8(const GemmArgs& g, int64_t m0, int64_t n0) {
  v4f acc0 = {}, acc1 = {};
  const float* a = g.a + m0 * g.lda;
  const float* b = g.b + n0;
  for (int64_t k = 0; k < g.K; ++k) {
    const v4f x = {a[k], a[k], a[k], a[k]};
    acc0 += x * load4(b + k * g.ldb);
    acc1 += x * load4(b + k * g.ldb + 4);
  }
  float* c = g.c + m0 * g.ldc + n0;
  for (int j = 0; j < 4; ++j) c[j] = finish(acc0[j], m0, n0 + j, g);
  for (int j = 0; j < 4; ++j) c[4 + j] = finish(acc1[j], m0, n0 + 4 + j, g);
}

template <typename Acc, int MR, int NR>
void gemm_impl(const GemmArgs& g, const GemmRange& r) {
  const int64_t m_end = std::min(r.m_end, g.M);
  const int64_t n_end = std::min(r.n_end, g.N);
  // Column panels outer, rows inner: one K x NR panel of B stays in cache
  // while every row block of A streams past it (the conv case has a large
  // B = im2col matrix and a small A = weights).
  int64_t n = r.n_begin;
  for (; n + NR <= n_end; n += NR) {
    int64_t m = r.m_begin;
    for (; m + MR <= m_end; m += MR) {
      if constexpr (std::is_same_v<Acc, float> && MR == 4 && NR == 8) {
        block_f32_4x8(g, m, n);
      } else {
        block<Acc, MR, NR>(g, m, n);
      }
    }
    for (; m < m_end; ++m) {
      if constexpr (std::is_same_v<Acc, float> && NR == 8) {
        block_f32_1x8(g, m, n);
      } else {
        block<Acc, 1, NR>(g, m, n);
      }
    }
  }
  for (; n < n_end; ++n)
    for (int64_t m = r.m_begin; m < m_end; ++m) single<Acc>(g, m, n);
}

}  // namespace

void gemm_f32_scalar(const GemmArgs& args, const GemmRange& range) {
  gemm_impl<float, 4, 8>(args, range);
}

void gemm_f32_acc64_scalar(const GemmArgs& args, const GemmRange& range) {
  gemm_impl<double, 4, 4>(args, range);
}

}  // namespace i2a::kernels
