// Rotary position code applied to rows of a rows x n matrix (row stride ld),
// rows [row_begin, row_end), in place:
//   y[2i]   = x[2i]   * cos[2i]   + (-x[2i+1]) * sin[2i]
//   y[2i+1] = x[2i+1] * cos[2i+1] +   x[2i]    * sin[2i+1]
// (products rounded, then the sum: PyTorch's x*cos + rot(x)*sin). cos/sin are
// per-row (row stride n), as produced by runtime/position_code.h.
#pragma once

#include <cstdint>

namespace i2a::kernels {

using RotaryFn = void (*)(float* x, int64_t n, int64_t ld, const float* cos, const float* sin,
                          int64_t row_begin, int64_t row_end);

void rotary_apply_scalar(float* x, int64_t n, int64_t ld, const float* cos, const float* sin,
                         int64_t row_begin, int64_t row_end);

}  // namespace i2a::kernels
