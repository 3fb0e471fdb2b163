// Position codes of the policy (policy doc §5 and §8.1), float32.
//
// rotary3d: for n points (x, y, z) and feature size F (divisible by 6),
//   d = F / 3, freq_k = exp(2k * float32(-ln(10000) / d)), k < d / 2;
//   cos row = [cos(x f0), cos(x f0), cos(x f1), cos(x f1), ..., same for y, z]
//   sin row likewise; rows of n x F written to cos_out / sin_out.
// sinusoidal: SinusoidalPosEmb(F)(s) = [sin(s w_k), cos(s w_k)], half = F/2,
//   w_k = exp(k * float32(-ln(10000) / (half - 1))).
// Elementary functions are evaluated in double and rounded once, i.e.
// (almost always) correctly rounded; PyTorch's SLEEF versions are within
// 1 ulp of that.
#pragma once

#include <cstdint>

namespace i2a::runtime {

void rotary3d(const float* xyz, int64_t xyz_stride, int64_t n, int64_t feature_dim, float* cos_out,
              float* sin_out);

void sinusoidal_embedding(float s, int64_t feature_dim, float* out);

}  // namespace i2a::runtime
