// Unnormalised softmax rows for the denoising head's attention, in place,
// rows [row_begin, row_end) of a rows x n matrix with row stride ld:
//   x_j <- e_j = exp_nonpositive_fma(x_j - max)   (exp_nonpositive_fma.h)
//   inv_sum[r] = 1.0f / s,  s = the float sum of the row's e_j
// The caller applies inv_sum to the attention output (15 values per row and
// head) instead of to the n probabilities: out = float(P_e v) * inv_sum.
//
// Why a second softmax contract: softmax_rows (softmax.h) sums in double and
// evaluates its exponential without FMA, and in the head (head dim 15) it
// cost more than the q k^T product itself. This one is the same function
// within float rounding, about half the instructions: FMA polynomial, float
// sum fused into the exponential pass, no normalisation pass. The encoder
// keeps softmax_rows (its features decide farthest point sampling).
//
// The sum's order is part of the contract, so every ISA gives the scalar
// kernel's bits: 16 lanes (lane j % 16) accumulated in j order from +0,
// then the tree l[i] += l[i+8] (i < 8), l[i] += l[i+4] (i < 4),
// l[i] += l[i+2] (i < 2), s = l[0] + l[1]. The maximum is lane-wise (order
// does not matter for finite inputs). A row of -inf / NaN yields NaN
// (never used: inputs are checked finite up front).
#pragma once

#include <cstdint>

namespace i2a::kernels {

using SoftmaxExpFn = void (*)(float* x, int64_t n, int64_t ld, int64_t row_begin, int64_t row_end,
                              float* inv_sum);

void softmax_exp_f32_fma_lanes16_scalar(float* x, int64_t n, int64_t ld, int64_t row_begin, int64_t row_end,
                                        float* inv_sum);
// Same bits as the scalar kernel (softmax_exp_vector.inc says why).
void softmax_exp_f32_fma_lanes16_avx2(float* x, int64_t n, int64_t ld, int64_t row_begin, int64_t row_end,
                                      float* inv_sum);
void softmax_exp_f32_fma_lanes16_avx512(float* x, int64_t n, int64_t ld, int64_t row_begin, int64_t row_end,
                                        float* inv_sum);
void softmax_exp_f32_fma_lanes16_neon(float* x, int64_t n, int64_t ld, int64_t row_begin, int64_t row_end,
                                      float* inv_sum);

}  // namespace i2a::kernels
