// AVX2 peak loop (fma_peak.h): 14 ymm FMA chains, compiled with -mavx2 -mfma.
// 14, not 16: with the two constants 16 chains need 18 of the 16 ymm
// registers, and GCC kept three chains on the stack (a store-reload per FMA),
// which read ~83 % of the real peak: the 6 x 16 GEMM then measured 107-130 %.
#include <immintrin.h>

#include "kernels/peak/fma_peak.h"

namespace i2a::kernels {

float fma_peak_loop_avx2(int64_t iterations, float seed) {
  constexpr int kChains = 14;  // fma_peak_flops_per_iteration
  __m256 acc[kChains];
  for (int i = 0; i < kChains; ++i) acc[i] = _mm256_set1_ps(seed + static_cast<float>(i) * 1e-3f);
  const __m256 x = _mm256_set1_ps(0.999999f), y = _mm256_set1_ps(1e-7f);
  for (int64_t it = 0; it < iterations; ++it) {
#pragma GCC unroll 14
    for (int i = 0; i < kChains; ++i) acc[i] = _mm256_fmadd_ps(acc[i], x, y);
  }
  __m256 s = acc[0];
  for (int i = 1; i < kChains; ++i) s = _mm256_add_ps(s, acc[i]);
  alignas(32) float lanes[8];
  _mm256_store_ps(lanes, s);
  float t = 0.0f;
  for (float v : lanes) t += v;
  return t;
}

}  // namespace i2a::kernels
