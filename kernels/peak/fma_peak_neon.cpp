// NEON peak loop (fma_peak.h): 16 q-register FMA chains.
#include <arm_neon.h>

#include "kernels/peak/fma_peak.h"

namespace i2a::kernels {

float fma_peak_loop_neon(int64_t iterations, float seed) {
  float32x4_t acc[16];
  for (int i = 0; i < 16; ++i) acc[i] = vdupq_n_f32(seed + static_cast<float>(i) * 1e-3f);
  const float32x4_t x = vdupq_n_f32(0.999999f), y = vdupq_n_f32(1e-7f);
  for (int64_t it = 0; it < iterations; ++it) {
#pragma GCC unroll 16
    for (int i = 0; i < 16; ++i) acc[i] = vfmaq_f32(y, acc[i], x);
  }
  float32x4_t s = acc[0];
  for (int i = 1; i < 16; ++i) s = vaddq_f32(s, acc[i]);
  return vaddvq_f32(s);
}

}  // namespace i2a::kernels
