// AVX2 fused attention (fused_attention.h): the shared vector body with 8
// query rows per tile (8 float lanes), output columns 8 at a time (16 ymm),
// built with -mavx2 -mfma; the same bits as the scalar kernel.
#include <immintrin.h>

#include "kernels/attention/exp_nonpositive_fma.h"
#include "kernels/attention/fused_attention.h"
#include "kernels/attention/softmax_vector.inc"

namespace {
inline Vec<8>::F fmadd(Vec<8>::F a, Vec<8>::F b, Vec<8>::F c) { return _mm256_fmadd_ps(a, b, c); }
inline Vec<8>::F splat(float x) { return _mm256_set1_ps(x); }
}  // namespace

#include "kernels/attention/softmax_exp_vector.inc"
#include "kernels/attention/fused_attention_vector.inc"

namespace i2a::kernels {

void attention_f32_fused_softmax_exp_8rows_avx2(const FusedAttentionArgs& args, int64_t row_begin,
                                                int64_t row_end, float* scratch) {
  fused_attention_vector<8, 8, 8>(args, row_begin, row_end, scratch);
}

}  // namespace i2a::kernels
