// exp(x) for x <= 0 with fused multiply-adds: exp_nonpositive.h's
// Cody-Waite reduction and Cephes polynomial, each multiply-add one
// correctly rounded FMA (std::fma here; _mm*_fmadd_ps / vfmaq_f32 in the
// vector kernels, the same operation, hence the same bits). About half the
// operations of exp_nonpositive(); x < -87 gives 0.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>

namespace i2a::kernels {

namespace exp_fma_constants {
constexpr float kLo = -87.0f;
constexpr float kLog2e = 1.44269504088896341f;
constexpr float kShifter = 12582912.0f;  // 1.5 * 2^23: float addition rounds to an integer
constexpr float kMinusLn2Hi = -0.693359375f;
constexpr float kMinusLn2Lo = 2.12194440e-4f;
constexpr float kP0 = 1.9875691500e-4f, kP1 = 1.3981999507e-3f, kP2 = 8.3334519073e-3f,
                kP3 = 4.1665795894e-2f, kP4 = 1.6666665459e-1f, kP5 = 5.0000001201e-1f;
}  // namespace exp_fma_constants

inline float exp_nonpositive_fma(float x) {
  using namespace exp_fma_constants;
  const float clamped = x < kLo ? kLo : x;
  const float t = std::fma(clamped, kLog2e, kShifter);
  const float n = t - kShifter;
  float r = std::fma(n, kMinusLn2Hi, clamped);
  r = std::fma(n, kMinusLn2Lo, r);
  float p = kP0;
  p = std::fma(p, r, kP1);
  p = std::fma(p, r, kP2);
  p = std::fma(p, r, kP3);
  p = std::fma(p, r, kP4);
  p = std::fma(p, r, kP5);
  const float er = std::fma(p, r * r, r) + 1.0f;
  const int32_t e = static_cast<int32_t>(n) + 127;  // >= 1 for clamped >= -87
  const uint32_t bits = static_cast<uint32_t>(e) << 23;
  float scale;
  std::memcpy(&scale, &bits, sizeof(scale));
  const float y = er * scale;
  return x < kLo ? 0.0f : y;
}

}  // namespace i2a::kernels
