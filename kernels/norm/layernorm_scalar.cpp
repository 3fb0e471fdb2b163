// Scalar LayerNorm (contract in layernorm.h).
#include <cmath>

#include "kernels/norm/layernorm.h"

namespace i2a::kernels {

void layernorm_scalar(const float* x, int64_t n, const float* gamma, const float* beta, float eps,
                      float* y, int64_t row_begin, int64_t row_end) {
  for (int64_t r = row_begin; r < row_end; ++r) {
    const float* xr = x + r * n;
    float* yr = y + r * n;
    double mean = 0.0;
    for (int64_t i = 0; i < n; ++i) mean += static_cast<double>(xr[i]);
    mean /= static_cast<double>(n);
    double var = 0.0;
    for (int64_t i = 0; i < n; ++i) {
      const double d = static_cast<double>(xr[i]) - mean;
      var += d * d;
    }
    var /= static_cast<double>(n);
    const double rstd = 1.0 / std::sqrt(var + static_cast<double>(eps));
    for (int64_t i = 0; i < n; ++i) {
      const double v = (static_cast<double>(xr[i]) - mean) * rstd * static_cast<double>(gamma[i]) +
                       static_cast<double>(beta[i]);
      yr[i] = static_cast<float>(v);
    }
  }
}

}  // namespace i2a::kernels
