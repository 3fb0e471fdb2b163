// Scalar bilinear resize (contract in bilinear.h).
#include "kernels/resize/bilinear.h"

namespace i2a::kernels {
namespace {

struct Tap {
  int64_t i0, i1;
  float l0, l1;
};

inline Tap source_tap(int64_t in, int64_t out, int64_t d) {
  const float scale = static_cast<float>(in) / static_cast<float>(out);
  float src = scale * (static_cast<float>(d) + 0.5f) - 0.5f;
  if (src < 0.0f) src = 0.0f;
  const int64_t i0 = static_cast<int64_t>(src);
  const int64_t i1 = i0 < in - 1 ? i0 + 1 : i0;
  const float l1 = src - static_cast<float>(i0);
  return {i0, i1, 1.0f - l1, l1};
}

}  // namespace

void bilinear_resize_scalar(const float* input, int64_t height, int64_t width, float* output,
                            int64_t out_height, int64_t out_width, int64_t c_begin, int64_t c_end) {
  for (int64_t c = c_begin; c < c_end; ++c) {
    const float* plane = input + c * height * width;
    float* out = output + c * out_height * out_width;
    for (int64_t oy = 0; oy < out_height; ++oy) {
      const Tap ty = source_tap(height, out_height, oy);
      const float* r0 = plane + ty.i0 * width;
      const float* r1 = plane + ty.i1 * width;
      for (int64_t ox = 0; ox < out_width; ++ox) {
        const Tap tx = source_tap(width, out_width, ox);
        const float top = tx.l0 * r0[tx.i0] + tx.l1 * r0[tx.i1];
        const float bottom = tx.l0 * r1[tx.i0] + tx.l1 * r1[tx.i1];
        out[oy * out_width + ox] = ty.l0 * top + ty.l1 * bottom;
      }
    }
  }
}

}  // namespace i2a::kernels
