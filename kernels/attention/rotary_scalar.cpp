// Scalar rotary application (contract in rotary.h).
#include "kernels/attention/rotary.h"

namespace i2a::kernels {

void rotary_apply_scalar(float* x, int64_t n, int64_t ld, const float* cos, const float* sin,
                         int64_t row_begin, int64_t row_end) {
  for (int64_t r = row_begin; r < row_end; ++r) {
    float* xr = x + r * ld;
    const float* c = cos + r * n;
    const float* s = sin + r * n;
    for (int64_t i = 0; i + 1 < n; i += 2) {
      const float x0 = xr[i], x1 = xr[i + 1];
      const float y0 = x0 * c[i] + (-x1) * s[i];
      const float y1 = x1 * c[i + 1] + x0 * s[i + 1];
      xr[i] = y0;
      xr[i + 1] = y1;
    }
  }
}

}  // namespace i2a::kernels
