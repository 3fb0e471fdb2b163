// AVX-512 fused attention (fused_attention.h): the shared vector body with
// 16 query rows per tile (16 float lanes), all 16 output columns in one
// sweep (32 zmm), built with -mavx512f; the same bits as the scalar kernel.
#include <immintrin.h>

#include "kernels/attention/exp_nonpositive_fma.h"
#include "kernels/attention/fused_attention.h"
#include "kernels/attention/softmax_vector.inc"

namespace {
inline Vec<16>::F fmadd(Vec<16>::F a, Vec<16>::F b, Vec<16>::F c) { return _mm512_fmadd_ps(a, b, c); }
inline Vec<16>::F splat(float x) { return _mm512_set1_ps(x); }
}  // namespace

#include "kernels/attention/softmax_exp_vector.inc"
#include "kernels/attention/fused_attention_vector.inc"

namespace i2a::kernels {

void attention_f32_fused_softmax_exp_16rows_avx512(const FusedAttentionArgs& args, int64_t row_begin,
                                                   int64_t row_end, float* scratch) {
  fused_attention_vector<16, 8, 16>(args, row_begin, row_end, scratch);
}

}  // namespace i2a::kernels
