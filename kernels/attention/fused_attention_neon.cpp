// NEON fused attention (fused_attention.h): the shared vector body with 4
// query rows per tile (4 float lanes), output columns 8 at a time; the same
// bits as the scalar kernel.
#include <arm_neon.h>

#include "kernels/attention/exp_nonpositive_fma.h"
#include "kernels/attention/fused_attention.h"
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
inline Vec<4>::F splat(float x) {
  const float32x4_t y = vdupq_n_f32(x);
  Vec<4>::F out;
  std::memcpy(&out, &y, sizeof(out));
  return out;
}
}  // namespace

#include "kernels/attention/softmax_exp_vector.inc"
#include "kernels/attention/fused_attention_vector.inc"

namespace i2a::kernels {

void attention_f32_fused_softmax_exp_4rows_neon(const FusedAttentionArgs& args, int64_t row_begin,
                                                int64_t row_end, float* scratch) {
  fused_attention_vector<4, 8, 8>(args, row_begin, row_end, scratch);
}

}  // namespace i2a::kernels
