// AVX2 softmax (softmax.h, softmax_exp.h): the shared vector bodies with 8
// float lanes, built with -mavx2 -mfma; the same bits as the scalar kernels.
#include <immintrin.h>

#include "kernels/attention/exp_nonpositive.h"
#include "kernels/attention/exp_nonpositive_fma.h"
#include "kernels/attention/softmax.h"
#include "kernels/attention/softmax_exp.h"
#include "kernels/attention/softmax_vector.inc"

namespace {
inline Vec<8>::F fmadd(Vec<8>::F a, Vec<8>::F b, Vec<8>::F c) { return _mm256_fmadd_ps(a, b, c); }
}  // namespace

#include "kernels/attention/softmax_exp_vector.inc"

namespace i2a::kernels {

void softmax_rows_avx2(float* x, int64_t n, int64_t ld, int64_t row_begin, int64_t row_end) {
  softmax_rows_vector<8>(x, n, ld, row_begin, row_end);
}

void softmax_exp_f32_fma_lanes16_avx2(float* x, int64_t n, int64_t ld, int64_t row_begin, int64_t row_end,
                                      float* inv_sum) {
  softmax_exp_rows_vector<8>(x, n, ld, row_begin, row_end, inv_sum);
}

}  // namespace i2a::kernels
