// Scalar softmax (contract in softmax.h).
#include <cmath>
#include <cstring>

#include "kernels/attention/softmax.h"
#include "kernels/attention/exp_nonpositive.h"

namespace i2a::kernels {

void softmax_rows_scalar(float* x, int64_t n, int64_t ld, int64_t row_begin, int64_t row_end) {
  for (int64_t r = row_begin; r < row_end; ++r) {
    float* row = x + r * ld;
    float mx = row[0];
    for (int64_t j = 1; j < n; ++j) mx = row[j] > mx ? row[j] : mx;
    int64_t k = 0;
    const v4f_exp vmx = {mx, mx, mx, mx};
    for (; k + 4 <= n; k += 4) {
      v4f_exp v;
      std::memcpy(&v, row + k, sizeof(v));
      v = exp_nonpositive4(v - vmx);
      std::memcpy(row + k, &v, sizeof(v));
    }
    for (; k < n; ++k) row[k] = exp_nonpositive(row[k] - mx);
    // Four interleaved double partial sums (lane j % 4), combined in lane
    // order: a fixed order, and no serial add chain.
    double lane[4] = {0.0, 0.0, 0.0, 0.0};
    int64_t j = 0;
    for (; j + 4 <= n; j += 4)
      for (int l = 0; l < 4; ++l) lane[l] += static_cast<double>(row[j + l]);
    for (int l = 0; j < n; ++j, ++l) lane[l] += static_cast<double>(row[j]);
    const double sum = ((lane[0] + lane[1]) + lane[2]) + lane[3];
    const float inv = static_cast<float>(1.0 / sum);
    for (int64_t i = 0; i < n; ++i) row[i] *= inv;
  }
}

}  // namespace i2a::kernels
