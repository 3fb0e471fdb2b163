// Scalar unnormalised softmax (contract in softmax_exp.h).
#include "kernels/attention/exp_nonpositive_fma.h"
#include "kernels/attention/softmax_exp.h"

namespace i2a::kernels {

void softmax_exp_f32_fma_lanes16_scalar(float* x, int64_t n, int64_t ld, int64_t row_begin, int64_t row_end,
                                        float* inv_sum) {
  for (int64_t r = row_begin; r < row_end; ++r) {
    float* row = x + r * ld;
    float mx = row[0];
    for (int64_t j = 1; j < n; ++j) mx = row[j] > mx ? row[j] : mx;
    float lane[16] = {};
    for (int64_t j = 0; j < n; ++j) {
      const float e = exp_nonpositive_fma(row[j] - mx);
      row[j] = e;
      lane[j % 16] += e;
    }
    for (int i = 0; i < 8; ++i) lane[i] += lane[i + 8];
    for (int i = 0; i < 4; ++i) lane[i] += lane[i + 4];
    for (int i = 0; i < 2; ++i) lane[i] += lane[i + 2];
    inv_sum[r] = 1.0f / (lane[0] + lane[1]);
  }
}

}  // namespace i2a::kernels
