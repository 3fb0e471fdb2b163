// AVX-512 softmax (softmax.h, softmax_exp.h): the shared vector bodies with
// 16 float lanes, built with -mavx512f; the same bits as the scalar kernels.
#include <immintrin.h>

#include "kernels/attention/exp_nonpositive.h"
#include "kernels/attention/exp_nonpositive_fma.h"
#include "kernels/attention/softmax.h"
#include "kernels/attention/softmax_exp.h"
#include "kernels/attention/softmax_vector.inc"

namespace {
inline Vec<16>::F fmadd(Vec<16>::F a, Vec<16>::F b, Vec<16>::F c) { return _mm512_fmadd_ps(a, b, c); }
}  // namespace

#include "kernels/attention/softmax_exp_vector.inc"

namespace i2a::kernels {

void softmax_rows_avx512(float* x, int64_t n, int64_t ld, int64_t row_begin, int64_t row_end) {
  softmax_rows_vector<16>(x, n, ld, row_begin, row_end);
}

void softmax_exp_f32_fma_lanes16_avx512(float* x, int64_t n, int64_t ld, int64_t row_begin, int64_t row_end,
                                        float* inv_sum) {
  softmax_exp_rows_vector<16>(x, n, ld, row_begin, row_end, inv_sum);
}

}  // namespace i2a::kernels
