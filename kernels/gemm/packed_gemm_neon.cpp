// NEON (aarch64) packed micro-kernels (contract in packed_gemm.h). AdvSIMD
// is part of the aarch64 base ISA, so no extra flag is needed.
//   6 x 16: 24 q-register accumulators, 4 panel loads + 6 broadcasts per k;
//   12 x 8: 24 accumulators, for N <= 8 per panel (attention values).
// vfmaq_f32 is a fused multiply-add per lane, the portable kernel's std::fma:
// the same bits.
#include <arm_neon.h>

#include "kernels/conv2d/conv_gemm.h"
#include "kernels/gemm/packed_gemm.h"
#include "kernels/gemm/packed_gemm_driver.inc"

namespace i2a::kernels {
namespace {

template <int MRmax, int NV>
struct NeonMicro {
  static constexpr int kMR = MRmax;
  static constexpr int kNR = 4 * NV;
  static constexpr bool kMasksColumns = false;
  static void copy_row(const float* src, int64_t n, float* dst) {
    int64_t k = 0;
    for (; k + 4 <= n; k += 4) vst1q_f32(dst + k, vld1q_f32(src + k));
    for (; k < n; ++k) dst[k] = src[k];
  }
  // L: where A's elements are (packed_gemm_driver.inc, a_at).
  template <int R, ALayout L>
  static void tile(int64_t kc, const float* a, int64_t lda, const float* bp, float* c, int64_t ldc,
                   const float* start, const float* start_m, bool first, bool relu, int64_t nv) {
    (void)nv;  // always kNR: partial panels go through the driver's local tile
    float32x4_t acc[R][NV];
    for (int i = 0; i < R; ++i)
      for (int j = 0; j < NV; ++j) acc[i][j] = vdupq_n_f32(0.0f);
    for (int64_t k = 0; k < kc; ++k) {
      float32x4_t b[NV];
      for (int j = 0; j < NV; ++j) b[j] = vld1q_f32(bp + k * kNR + 4 * j);
      for (int i = 0; i < R; ++i) {
        const float32x4_t av = vld1q_dup_f32(a_at<L, kMR>(a, lda, i, k));
        for (int j = 0; j < NV; ++j) acc[i][j] = vfmaq_f32(acc[i][j], av, b[j]);
      }
    }
    const float32x4_t zero = vdupq_n_f32(0.0f);
    for (int i = 0; i < R; ++i) {
      float* out = c + i * ldc;
      for (int j = 0; j < NV; ++j) {
        const float32x4_t first_base = start_m != nullptr ? vdupq_n_f32(start_m[i])
                                       : start != nullptr ? vld1q_f32(start + 4 * j)
                                                          : zero;
        const float32x4_t base = first ? first_base : vld1q_f32(out + 4 * j);
        float32x4_t v = vaddq_f32(base, acc[i][j]);
        if (relu) v = vbslq_f32(vcltq_f32(v, zero), zero, v);
        vst1q_f32(out + 4 * j, v);
      }
    }
  }
};

}  // namespace

void gemm_f32_fma_k256_packed_6x16_neon(const PackedGemmArgs& args, const GemmRange& range) {
  packed_gemm_driver<NeonMicro<6, 4>, ALayout::kRows>(args, range);
}

void gemm_f32_fma_k256_packed_12x8_neon(const PackedGemmArgs& args, const GemmRange& range) {
  packed_gemm_driver<NeonMicro<12, 2>, ALayout::kKMajor>(args, range);
}

void conv2d_f32_fma_k256_implicit_6x16_neon(const ConvGemmArgs& args, const ConvRange& range, float* panel) {
  conv_gemm_driver<NeonMicro<6, 4>>(args, range, panel);
}

}  // namespace i2a::kernels
