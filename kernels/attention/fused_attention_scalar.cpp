// Scalar fused attention (contract in fused_attention.h): the reference,
// written as the definition, one query row at a time.
#include <cmath>

#include "kernels/attention/exp_nonpositive_fma.h"
#include "kernels/attention/fused_attention.h"

namespace i2a::kernels {

void attention_f32_fused_softmax_exp_1row_scalar(const FusedAttentionArgs& a, int64_t row_begin, int64_t row_end,
                                                 float* scratch) {
  const int64_t s = a.keys, hd = a.head_dim;
  float* e = scratch;  // this row's scores, then exponentials
  for (int64_t r = row_begin; r < row_end; ++r) {
    const float* q = a.q + r * a.ldq;
    for (int64_t j = 0; j < s; ++j) {
      const float* k = a.k + j * a.ldk;
      float acc = 0.0f;
      for (int64_t d = 0; d < hd; ++d) acc = std::fma(q[d], k[d], acc);
      e[j] = acc;
    }
    float mx = e[0];
    for (int64_t j = 1; j < s; ++j) mx = e[j] > mx ? e[j] : mx;
    float lane[16] = {};
    for (int64_t j = 0; j < s; ++j) {
      e[j] = exp_nonpositive_fma(e[j] - mx);
      lane[j % 16] += e[j];
    }
    for (int i = 0; i < 8; ++i) lane[i] += lane[i + 8];
    for (int i = 0; i < 4; ++i) lane[i] += lane[i + 4];
    for (int i = 0; i < 2; ++i) lane[i] += lane[i + 2];
    const float inv = 1.0f / (lane[0] + lane[1]);
    float* out = a.out + r * a.ldo;
    for (int64_t i = 0; i < hd; ++i) {
      float c = 0.0f;
      for (int64_t j0 = 0; j0 < s; j0 += 256) {
        const int64_t j1 = j0 + 256 < s ? j0 + 256 : s;
        float acc = 0.0f;
        for (int64_t j = j0; j < j1; ++j) acc = std::fma(e[j], a.v[j * a.ldv + i], acc);
        c = c + acc;
      }
      out[i] = c * inv;
    }
  }
}

}  // namespace i2a::kernels
