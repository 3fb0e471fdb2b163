// Bilinear resize of channel planes, F.interpolate(mode='bilinear',
// align_corners=False) semantics: for output index d the source coordinate is
// max((in/out) * (d + 0.5) - 0.5, 0) in float32, i0 = floor, i1 = min(i0+1,
// in-1), lambda = coordinate - i0; y = h0 * (w0*x00 + w1*x01) + h1 * (w0*x10
// + w1*x11) with h0 = 1 - h1 (float32, PyTorch's order). Planes [c_begin,
// c_end) of a C x H x W input are written to C x Ho x Wo.
#pragma once

#include <cstdint>

namespace i2a::kernels {

using BilinearFn = void (*)(const float* input, int64_t height, int64_t width, float* output,
                            int64_t out_height, int64_t out_width, int64_t c_begin, int64_t c_end);

void bilinear_resize_scalar(const float* input, int64_t height, int64_t width, float* output,
                            int64_t out_height, int64_t out_width, int64_t c_begin, int64_t c_end);

}  // namespace i2a::kernels
