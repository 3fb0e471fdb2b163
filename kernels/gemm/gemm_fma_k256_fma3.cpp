// The FMA-chain GEMM (contract in gemm.h) for CPUs with FMA3/AVX: compiled
// with -mfma (per-file flag, kernels/CMakeLists.txt), selected by dispatch.cpp
// only when the CPU reports FMA. 4 x 16 tiles in AVX registers; every lane
// performs exactly the portable version's operations (one fused multiply-add
// per k, c = c + acc per 256-k block, ReLU by compare-and-select so that
// -0.0 and NaN pass as in the scalar code), so the bits are identical; edge
// tiles use the shared portable body.
#include <immintrin.h>

#include "kernels/gemm/gemm.h"
#include "kernels/gemm/gemm_fma_k256.inc"

namespace i2a::kernels {
namespace {

inline __m256 bias_vector(const GemmArgs& g, int64_t m, int64_t n) {
  if (g.bias_n != nullptr) return _mm256_loadu_ps(g.bias_n + n);
  if (g.bias_m != nullptr) return _mm256_set1_ps(g.bias_m[m]);
  return _mm256_setzero_ps();
}

inline __m256 relu(__m256 v) {
  const __m256 zero = _mm256_setzero_ps();
  return _mm256_blendv_ps(v, zero, _mm256_cmp_ps(v, zero, _CMP_LT_OQ));
}

template <int MR>
inline void tile_16(const GemmArgs& g, int64_t m0, int64_t n0) {
  __m256 c[MR][2];
  for (int i = 0; i < MR; ++i) {
    c[i][0] = bias_vector(g, m0 + i, n0);
    c[i][1] = bias_vector(g, m0 + i, n0 + 8);
  }
  for (int64_t k0 = 0; k0 < g.K; k0 += kKBlock) {
    const int64_t k1 = std::min(g.K, k0 + kKBlock);
    __m256 acc[MR][2];
    for (int i = 0; i < MR; ++i) acc[i][0] = acc[i][1] = _mm256_setzero_ps();
    for (int64_t k = k0; k < k1; ++k) {
      const float* brow = g.b + k * g.ldb + n0;
      const __m256 b0 = _mm256_loadu_ps(brow);
      const __m256 b1 = _mm256_loadu_ps(brow + 8);
      for (int i = 0; i < MR; ++i) {
        const __m256 a = _mm256_set1_ps(g.a[(m0 + i) * g.lda + k]);
        acc[i][0] = _mm256_fmadd_ps(a, b0, acc[i][0]);
        acc[i][1] = _mm256_fmadd_ps(a, b1, acc[i][1]);
      }
    }
    for (int i = 0; i < MR; ++i) {
      c[i][0] = _mm256_add_ps(c[i][0], acc[i][0]);
      c[i][1] = _mm256_add_ps(c[i][1], acc[i][1]);
    }
  }
  for (int i = 0; i < MR; ++i) {
    float* out = g.c + (m0 + i) * g.ldc + n0;
    _mm256_storeu_ps(out, g.relu ? relu(c[i][0]) : c[i][0]);
    _mm256_storeu_ps(out + 8, g.relu ? relu(c[i][1]) : c[i][1]);
  }
}

}  // namespace

void gemm_f32_fma_k256_fma3(const GemmArgs& g, const GemmRange& r) {
  const int64_t m_end = std::min(r.m_end, g.M);
  const int64_t n_end = std::min(r.n_end, g.N);
  int64_t n = r.n_begin;
  for (; n + 16 <= n_end; n += 16) {
    int64_t m = r.m_begin;
    for (; m + 4 <= m_end; m += 4) tile_16<4>(g, m, n);
    for (; m < m_end; ++m) tile_16<1>(g, m, n);
  }
  if (n < n_end) gemm_fma_k256_impl<4, 8>(g, {r.m_begin, m_end, n, n_end});
}

}  // namespace i2a::kernels
