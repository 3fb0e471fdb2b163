// Convolution building blocks, NCHW float32 images of one sample.
//
// A convolution is im2col (this family) followed by a GEMM (kernels/gemm):
// C[co, p] = sum_k W[co, k] * cols[k, p] with k = (ci * kh + dy) * kw + dx,
// the order of PyTorch's (Co, Ci, kh, kw) weight, so W needs no repacking.
// Padding taps contribute 0 * w terms (exact zeros, as in PyTorch's padded
// input). Output size: Ho = (H + 2 pad - kh) / stride + 1.
#pragma once

#include <cstdint>

namespace i2a::kernels {

struct ConvGeometry {
  int64_t channels = 0, height = 0, width = 0;  // input
  int64_t kernel = 1, stride = 1, pad = 0;      // square kernel
  int64_t out_height() const { return (height + 2 * pad - kernel) / stride + 1; }
  int64_t out_width() const { return (width + 2 * pad - kernel) / stride + 1; }
};

// Writes rows [row_begin, row_end) of the (C*k*k) x (Ho*Wo) column matrix.
using Im2colFn = void (*)(const float* input, const ConvGeometry& g, float* cols, int64_t row_begin,
                          int64_t row_end);
// Average pooling with kernel = stride = s (no padding), channels
// [c_begin, c_end): y = (sum of the s*s taps in row-major order) / (s*s).
using AvgPoolFn = void (*)(const float* input, int64_t channels, int64_t height, int64_t width,
                           int64_t s, float* output, int64_t c_begin, int64_t c_end);

void im2col_scalar(const float* input, const ConvGeometry& g, float* cols, int64_t row_begin,
                   int64_t row_end);
void avgpool_scalar(const float* input, int64_t channels, int64_t height, int64_t width, int64_t s,
                    float* output, int64_t c_begin, int64_t c_end);

}  // namespace i2a::kernels
