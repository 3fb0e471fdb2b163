// Scalar im2col and average pooling (contracts in conv2d.h).
#include "kernels/conv2d/conv2d.h"

namespace i2a::kernels {

void im2col_scalar(const float* input, const ConvGeometry& g, float* cols, int64_t row_begin,
                   int64_t row_end) {
  const int64_t ho = g.out_height(), wo = g.out_width();
  const int64_t kk = g.kernel * g.kernel;
  for (int64_t row = row_begin; row < row_end; ++row) {
    const int64_t ci = row / kk;
    const int64_t dy = (row % kk) / g.kernel;
    const int64_t dx = row % g.kernel;
    const float* plane = input + ci * g.height * g.width;
    float* out = cols + row * ho * wo;
    for (int64_t oy = 0; oy < ho; ++oy) {
      const int64_t iy = oy * g.stride - g.pad + dy;
      float* o = out + oy * wo;
      if (iy < 0 || iy >= g.height) {
        for (int64_t ox = 0; ox < wo; ++ox) o[ox] = 0.0f;
        continue;
      }
      const float* src = plane + iy * g.width;
      for (int64_t ox = 0; ox < wo; ++ox) {
        const int64_t ix = ox * g.stride - g.pad + dx;
        o[ox] = (ix >= 0 && ix < g.width) ? src[ix] : 0.0f;
      }
    }
  }
}

void avgpool_scalar(const float* input, int64_t channels, int64_t height, int64_t width, int64_t s,
                    float* output, int64_t c_begin, int64_t c_end) {
  (void)channels;
  const int64_t ho = height / s, wo = width / s;
  const float divisor = static_cast<float>(s * s);
  for (int64_t c = c_begin; c < c_end; ++c) {
    const float* plane = input + c * height * width;
    float* out = output + c * ho * wo;
    for (int64_t oy = 0; oy < ho; ++oy) {
      for (int64_t ox = 0; ox < wo; ++ox) {
        float sum = 0.0f;
        for (int64_t dy = 0; dy < s; ++dy)
          for (int64_t dx = 0; dx < s; ++dx) sum += plane[(oy * s + dy) * width + ox * s + dx];
        out[oy * wo + ox] = sum / divisor;
      }
    }
  }
}

}  // namespace i2a::kernels
