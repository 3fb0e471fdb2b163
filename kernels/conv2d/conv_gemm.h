// Implicit-GEMM convolution of one NCHW image on the packed GEMM's
// micro-kernels: y (Cout x Ho*Wo) = act(W (Cout x Cin*k*k, PyTorch's weight
// as stored, the A operand read in place) x cols + bias[co]), where the
// column matrix cols (conv2d.h's im2col order k = (ci * kh + dy) * kw + dx)
// is never materialised: the driver packs one NR-pixel panel of one 256-k
// block at a time into `panel` (conv_panel_floats(nr) floats, per thread)
// and runs every row tile of W over it.
//
// Arithmetic: the fma_k256 contract of gemm.h with a per-row start (c =
// bias[co]; per block of 256 k an FMA chain from 0; c = c + acc; ReLU), the
// same bits on every ISA. It is NOT the double-accumulating acc64 contract
// of the exact backbone path (runtime chooses, docs/kernels.md).
//
// Only output rows [m_begin, m_end) x pixels [p_begin, p_end) are written;
// p_begin must be a multiple of NR.
#pragma once

#include <cstdint>

#include "kernels/conv2d/conv2d.h"

namespace i2a::kernels {

struct ConvGemmArgs {
  const float* w = nullptr;     // Cout x (Cin k k)
  const float* bias = nullptr;  // Cout, optional
  int64_t cout = 0;
  ConvGeometry geo;             // input channels / size, kernel, stride, pad
  const float* x = nullptr;     // Cin x H x W
  float* y = nullptr;           // Cout x (Ho Wo)
  bool relu = false;
};

struct ConvRange {
  int64_t m_begin = 0, m_end = 0, p_begin = 0, p_end = 0;
};

using ConvGemmFn = void (*)(const ConvGemmArgs& args, const ConvRange& range, float* panel);

struct ConvGemm {
  ConvGemmFn fn = nullptr;
  int64_t nr = 0;
};

constexpr int64_t kConvKBlock = 256;
inline int64_t conv_panel_floats(int64_t nr) { return kConvKBlock * nr; }

// Packs cols[k0 .. k0 + kc) x pixels [p0, p0 + nv) into dst (kc x nr,
// columns nv.. zero): padding taps are exact zeros, as in PyTorch.
void pack_conv_panel(const ConvGemmArgs& g, int64_t k0, int64_t kc, int64_t p0, int64_t nv, int64_t nr, float* dst);
// The same floats with masked vector loads (conv_pack_vector.inc), for
// stride 1 and kernels up to 8 (others fall back to pack_conv_panel); the
// panel width must be a multiple of the ISA's lanes. Only on CPUs with the
// ISA (kernel_list.h: I2A_CONV_PACK_KERNELS).
using ConvPackFn = void (*)(const ConvGemmArgs& g, int64_t k0, int64_t kc, int64_t p0, int64_t nv, int64_t nr,
                            float* dst);
void pack_conv_panel_avx2(const ConvGemmArgs& g, int64_t k0, int64_t kc, int64_t p0, int64_t nv, int64_t nr,
                          float* dst);
void pack_conv_panel_avx512(const ConvGemmArgs& g, int64_t k0, int64_t kc, int64_t p0, int64_t nv, int64_t nr,
                            float* dst);

void conv2d_f32_fma_k256_implicit_4x16_scalar(const ConvGemmArgs& args, const ConvRange& range, float* panel);
void conv2d_f32_fma_k256_implicit_6x16_avx2(const ConvGemmArgs& args, const ConvRange& range, float* panel);
void conv2d_f32_fma_k256_implicit_12x32_avx512(const ConvGemmArgs& args, const ConvRange& range, float* panel);
void conv2d_f32_fma_k256_implicit_6x16_neon(const ConvGemmArgs& args, const ConvRange& range, float* panel);

}  // namespace i2a::kernels
