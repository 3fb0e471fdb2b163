// NEON softmax (softmax.h, softmax_exp.h): the shared vector bodies with 4
// float lanes (eight rows' double sums interleaved in softmax_rows); the
// same bits as the scalar kernels.
#include <arm_neon.h>

#include "kernels/attention/exp_nonpositive.h"
#include "kernels/attention/exp_nonpositive_fma.h"
#include "kernels/attention/softmax.h"
#include "kernels/attention/softmax_exp.h"
#include "kernels/attention/softmax_vector.inc"

namespace {
// float32x4_t is not GCC's generic vector type: convert through memcpy (free).
inline Vec<4>::F fmadd(Vec<4>::F a, Vec<4>::F b, Vec<4>::F c) {
  float32x4_t va, vb, vc;
  std::memcpy(&va, &a, sizeof(va));
  std::memcpy(&vb, &b, sizeof(vb));
  std::memcpy(&vc, &c, sizeof(vc));
  const float32x4_t y = vfmaq_f32(vc, va, vb);
  Vec<4>::F out;
  std::memcpy(&out, &y, sizeof(out));
  return out;
}
}  // namespace

#include "kernels/attention/softmax_exp_vector.inc"

namespace i2a::kernels {

void softmax_rows_neon(float* x, int64_t n, int64_t ld, int64_t row_begin, int64_t row_end) {
  softmax_rows_vector<4>(x, n, ld, row_begin, row_end);
}

void softmax_exp_f32_fma_lanes16_neon(float* x, int64_t n, int64_t ld, int64_t row_begin, int64_t row_end,
                                      float* inv_sum) {
  softmax_exp_rows_vector<4>(x, n, ld, row_begin, row_end, inv_sum);
}

}  // namespace i2a::kernels
