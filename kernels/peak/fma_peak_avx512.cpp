// AVX-512 peak loop (fma_peak.h): 16 zmm FMA chains, compiled with -mavx512f.
#include <immintrin.h>

#include "kernels/peak/fma_peak.h"

namespace i2a::kernels {

float fma_peak_loop_avx512(int64_t iterations, float seed) {
  __m512 acc[16];
  for (int i = 0; i < 16; ++i) acc[i] = _mm512_set1_ps(seed + static_cast<float>(i) * 1e-3f);
  const __m512 x = _mm512_set1_ps(0.999999f), y = _mm512_set1_ps(1e-7f);
  for (int64_t it = 0; it < iterations; ++it) {
#pragma GCC unroll 16
    for (int i = 0; i < 16; ++i) acc[i] = _mm512_fmadd_ps(acc[i], x, y);
  }
  __m512 s = acc[0];
  for (int i = 1; i < 16; ++i) s = _mm512_add_ps(s, acc[i]);
  alignas(64) float lanes[16];
  _mm512_store_ps(lanes, s);
  float t = 0.0f;
  for (float v : lanes) t += v;
  return t;
}

}  // namespace i2a::kernels
