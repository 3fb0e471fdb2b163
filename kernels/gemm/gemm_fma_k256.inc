// Body of the FMA-chain GEMM (gemm.h, gemm_f32_fma_k256): the portable
// reference, also used by the -mfma file for its edge tiles. std::fma is
// exactly rounded whether or not the CPU has FMA instructions.
#include <algorithm>
#include <cmath>

namespace {

constexpr int64_t kKBlock = 256;

inline float start_value(const i2a::kernels::GemmArgs& g, int64_t m, int64_t n) {
  if (g.bias_n != nullptr) return g.bias_n[n];
  if (g.bias_m != nullptr) return g.bias_m[m];
  return 0.0f;
}

template <int MR, int NR>
inline void block(const i2a::kernels::GemmArgs& g, int64_t m0, int64_t n0) {
  float c[MR][NR];
  for (int i = 0; i < MR; ++i)
    for (int j = 0; j < NR; ++j) c[i][j] = start_value(g, m0 + i, n0 + j);
  for (int64_t k0 = 0; k0 < g.K; k0 += kKBlock) {
    const int64_t k1 = std::min(g.K, k0 + kKBlock);
    float acc[MR][NR] = {};
    for (int64_t k = k0; k < k1; ++k) {
      const float* brow = g.b + k * g.ldb + n0;
      for (int i = 0; i < MR; ++i) {
        const float av = g.a[(m0 + i) * g.lda + k];
        for (int j = 0; j < NR; ++j) acc[i][j] = std::fma(av, brow[j], acc[i][j]);
      }
    }
    for (int i = 0; i < MR; ++i)
      for (int j = 0; j < NR; ++j) c[i][j] = c[i][j] + acc[i][j];
  }
  for (int i = 0; i < MR; ++i) {
    float* out = g.c + (m0 + i) * g.ldc + n0;
    for (int j = 0; j < NR; ++j) out[j] = (g.relu && c[i][j] < 0.0f) ? 0.0f : c[i][j];
  }
}

template <int MR, int NR>
void gemm_fma_k256_impl(const i2a::kernels::GemmArgs& g, const i2a::kernels::GemmRange& r) {
  const int64_t m_end = std::min(r.m_end, g.M);
  const int64_t n_end = std::min(r.n_end, g.N);
  int64_t n = r.n_begin;
  for (; n + NR <= n_end; n += NR) {
    int64_t m = r.m_begin;
    for (; m + MR <= m_end; m += MR) block<MR, NR>(g, m, n);
    for (; m < m_end; ++m) block<1, NR>(g, m, n);
  }
  for (; n < n_end; ++n)
    for (int64_t m = r.m_begin; m < m_end; ++m) block<1, 1>(g, m, n);
}

}  // namespace
