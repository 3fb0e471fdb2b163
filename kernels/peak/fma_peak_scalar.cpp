// Portable peak loop: 16 scalar std::fma chains (fma_peak.h). On x86-64
// without -mfma this is a libm call, so the "scalar" peak is what scalar
// code can reach here, not the vector units' peak.
#include <cmath>

#include "kernels/peak/fma_peak.h"

namespace i2a::kernels {

float fma_peak_loop_scalar(int64_t iterations, float seed) {
  float acc[16];
  for (int i = 0; i < 16; ++i) acc[i] = seed + static_cast<float>(i) * 1e-3f;
  const float x = 0.999999f, y = 1e-7f;
  for (int64_t it = 0; it < iterations; ++it) {
#pragma GCC unroll 16
    for (int i = 0; i < 16; ++i) acc[i] = std::fma(acc[i], x, y);
  }
  float s = 0.0f;
  for (float v : acc) s += v;
  return s;
}

int64_t fma_peak_flops_per_iteration(Isa isa) {
  switch (isa) {
    case Isa::kScalar: return 16 * 2;
    case Isa::kAvx2: return 14 * 8 * 2;  // 14 chains (fma_peak_avx2.cpp)
    case Isa::kAvx512: return 16 * 16 * 2;
    case Isa::kNeon: return 16 * 4 * 2;
  }
  return 0;
}

float fma_peak_loop(Isa isa, int64_t iterations, float seed) {
  switch (isa) {
#if defined(__x86_64__)
    case Isa::kAvx2: return fma_peak_loop_avx2(iterations, seed);
    case Isa::kAvx512: return fma_peak_loop_avx512(iterations, seed);
#endif
#if defined(__aarch64__)
    case Isa::kNeon: return fma_peak_loop_neon(iterations, seed);
#endif
    default: return fma_peak_loop_scalar(iterations, seed);
  }
}

}  // namespace i2a::kernels
