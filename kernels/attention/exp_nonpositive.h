// exp(x) for x <= 0 (softmax arguments x - max), in plain float arithmetic
// that the compiler can run in SIMD lanes: Cody-Waite reduction x = n ln2 + r
// (n by the 1.5 * 2^23 rounding trick), Cephes' degree-7 polynomial for
// exp(r) on [-ln2/2, ln2/2], scaling by 2^n through the exponent bits.
// Within 2 ulp of the exact value for x in [-87, 0] (tests/kernels measure
// it); x < -87 (results below 2^-126) gives 0. The same bits on every
// platform: no libm call, no FMA (-ffp-contract=off).
#pragma once

#include <cstdint>
#include <cstring>

namespace i2a::kernels {

inline float exp_nonpositive(float x) {
  const float clamped = x < -87.0f ? -87.0f : x;
  constexpr float kLog2e = 1.44269504088896341f;
  constexpr float kShifter = 12582912.0f;  // 1.5 * 2^23: float addition rounds to an integer
  const float t = clamped * kLog2e + kShifter;
  const float n = t - kShifter;
  constexpr float kLn2Hi = 0.693359375f;       // exact in 10 bits: n * kLn2Hi is exact
  constexpr float kLn2Lo = -2.12194440e-4f;
  const float r = (clamped - n * kLn2Hi) - n * kLn2Lo;
  float p = 1.9875691500e-4f;
  p = p * r + 1.3981999507e-3f;
  p = p * r + 8.3334519073e-3f;
  p = p * r + 4.1665795894e-2f;
  p = p * r + 1.6666665459e-1f;
  p = p * r + 5.0000001201e-1f;
  const float er = p * (r * r) + r + 1.0f;
  const int32_t e = static_cast<int32_t>(n) + 127;  // >= 1 for clamped >= -87
  const uint32_t bits = static_cast<uint32_t>(e) << 23;
  float scale;
  std::memcpy(&scale, &bits, sizeof(scale));
  const float y = er * scale;
  return x < -87.0f ? 0.0f : y;
}

// Four lanes at once (GCC/Clang generic vectors: SSE2 / NEON), the same
// operations as exp_nonpositive() lane by lane, hence the same bits.
using v4f_exp = float __attribute__((vector_size(16)));
using v4i_exp = int32_t __attribute__((vector_size(16)));

inline v4f_exp exp_nonpositive4(v4f_exp x) {
  const v4f_exp lo = {-87.0f, -87.0f, -87.0f, -87.0f};
  const v4i_exp below = x < lo;
  const v4f_exp clamped = below ? lo : x;
  const v4f_exp log2e = {1.44269504088896341f, 1.44269504088896341f, 1.44269504088896341f, 1.44269504088896341f};
  const v4f_exp shifter = {12582912.0f, 12582912.0f, 12582912.0f, 12582912.0f};
  const v4f_exp t = clamped * log2e + shifter;
  const v4f_exp n = t - shifter;
  const v4f_exp ln2hi = {0.693359375f, 0.693359375f, 0.693359375f, 0.693359375f};
  const v4f_exp ln2lo = {-2.12194440e-4f, -2.12194440e-4f, -2.12194440e-4f, -2.12194440e-4f};
  const v4f_exp r = (clamped - n * ln2hi) - n * ln2lo;
  v4f_exp p = {1.9875691500e-4f, 1.9875691500e-4f, 1.9875691500e-4f, 1.9875691500e-4f};
  p = p * r + 1.3981999507e-3f;
  p = p * r + 8.3334519073e-3f;
  p = p * r + 4.1665795894e-2f;
  p = p * r + 1.6666665459e-1f;
  p = p * r + 5.0000001201e-1f;
  const v4f_exp er = p * (r * r) + r + 1.0f;
  const v4i_exp e = __builtin_convertvector(n, v4i_exp) + 127;
  const v4i_exp bits = e << 23;
  v4f_exp scale;
  std::memcpy(&scale, &bits, sizeof(scale));
  const v4f_exp y = er * scale;
  const v4f_exp zero = {0.0f, 0.0f, 0.0f, 0.0f};
  return below ? zero : y;
}

}  // namespace i2a::kernels
