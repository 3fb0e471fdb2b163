// Scalar LayerNorm (contract in layernorm.h).
#include <cmath>

#include "kernels/norm/layernorm.h"

namespace i2a::kernels {

namespace {

// Four rows' statistics at once: each row keeps its own sequential double
// sums (the contract's order), the four chains only overlap in time.
void stats4(const float* x, int64_t n, double* mean, double* rstd, float eps) {
  double m[4] = {0.0, 0.0, 0.0, 0.0};
  for (int64_t i = 0; i < n; ++i)
    for (int r = 0; r < 4; ++r) m[r] += static_cast<double>(x[r * n + i]);
  double v[4] = {0.0, 0.0, 0.0, 0.0};
  for (int r = 0; r < 4; ++r) m[r] /= static_cast<double>(n);
  for (int64_t i = 0; i < n; ++i)
    for (int r = 0; r < 4; ++r) {
      const double d = static_cast<double>(x[r * n + i]) - m[r];
      v[r] += d * d;
    }
  for (int r = 0; r < 4; ++r) {
    mean[r] = m[r];
    rstd[r] = 1.0 / std::sqrt(v[r] / static_cast<double>(n) + static_cast<double>(eps));
  }
}

}  // namespace

void layernorm_scalar(const float* x, int64_t n, const float* gamma, const float* beta, float eps,
                      float* y, int64_t row_begin, int64_t row_end) {
  int64_t r = row_begin;
  for (; r + 4 <= row_end; r += 4) {
    double mean[4], rstd[4];
    stats4(x + r * n, n, mean, rstd, eps);
    for (int q = 0; q < 4; ++q) {
      const float* xr = x + (r + q) * n;
      float* yr = y + (r + q) * n;
      for (int64_t i = 0; i < n; ++i) {
        const double v = (static_cast<double>(xr[i]) - mean[q]) * rstd[q] * static_cast<double>(gamma[i]) +
                         static_cast<double>(beta[i]);
        yr[i] = static_cast<float>(v);
      }
    }
  }
  for (; r < row_end; ++r) {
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
