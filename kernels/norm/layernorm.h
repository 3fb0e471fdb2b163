// LayerNorm over the last dimension: y = (x - mean) / sqrt(var + eps) * gamma
// + beta, biased variance, for rows [row_begin, row_end) of a rows x n
// matrix (row stride n). Mean and variance are computed in double (two
// passes) and the result rounded once per element, which keeps the error
// far below the float32 rounding of PyTorch's own kernel. x and y may alias.
#pragma once

#include <cstdint>

namespace i2a::kernels {

using LayerNormFn = void (*)(const float* x, int64_t n, const float* gamma, const float* beta,
                             float eps, float* y, int64_t row_begin, int64_t row_end);

void layernorm_scalar(const float* x, int64_t n, const float* gamma, const float* beta, float eps,
                      float* y, int64_t row_begin, int64_t row_end);

}  // namespace i2a::kernels
