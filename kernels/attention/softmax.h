// Row-wise softmax over the last dimension, in place, rows [row_begin,
// row_end) of a rows x n matrix with row stride ld:
// y_j = e_j * float(1 / sum_j e_j), e_j = exp_nonpositive(x_j - max)
// (exp_nonpositive.h: within 2 ulp, platform-independent bits); the sum is
// accumulated in double over four interleaved lanes (j % 4), then
// ((l0 + l1) + l2) + l3. A row of -inf / NaN yields NaN (never used: inputs are checked
// finite up front).
#pragma once

#include <cstdint>

namespace i2a::kernels {

using SoftmaxFn = void (*)(float* x, int64_t n, int64_t ld, int64_t row_begin, int64_t row_end);

void softmax_rows_scalar(float* x, int64_t n, int64_t ld, int64_t row_begin, int64_t row_end);
// Same bits as the scalar kernel (softmax_vector.inc says why).
void softmax_rows_avx2(float* x, int64_t n, int64_t ld, int64_t row_begin, int64_t row_end);
void softmax_rows_avx512(float* x, int64_t n, int64_t ld, int64_t row_begin, int64_t row_end);
void softmax_rows_neon(float* x, int64_t n, int64_t ld, int64_t row_begin, int64_t row_end);

}  // namespace i2a::kernels
