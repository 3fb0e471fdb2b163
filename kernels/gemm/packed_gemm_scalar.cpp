// Portable packed micro-kernels (packed_gemm.h): the reference every ISA's
// variant is tested against, and the table's choice on CPUs without one.
// std::fma is exactly rounded everywhere (a libm call without FMA hardware).
#include <cmath>

#include "kernels/conv2d/conv_gemm.h"
#include "kernels/gemm/packed_gemm.h"
#include "kernels/gemm/packed_gemm_driver.inc"

namespace i2a::kernels {
namespace {

template <int MRmax, int NR>
struct PortableMicro {
  static constexpr int kMR = MRmax;
  static constexpr int kNR = NR;
  static constexpr bool kMasksColumns = false;
  // L: where A's elements are (packed_gemm_driver.inc, a_at).
  template <int R, ALayout L>
  static void tile(int64_t kc, const float* a, int64_t lda, const float* bp, float* c, int64_t ldc,
                   const float* start, const float* start_m, bool first, bool relu, int64_t nv) {
    (void)nv;  // always kNR: partial panels go through the driver's local tile
    float acc[R][NR] = {};
    for (int64_t k = 0; k < kc; ++k) {
      const float* b = bp + k * NR;
      for (int i = 0; i < R; ++i) {
        const float av = *a_at<L, kMR>(a, lda, i, k);
        for (int j = 0; j < NR; ++j) acc[i][j] = std::fma(av, b[j], acc[i][j]);
      }
    }
    for (int i = 0; i < R; ++i) {
      float* out = c + i * ldc;
      for (int j = 0; j < NR; ++j) {
        const float first_base = start_m != nullptr ? start_m[i] : (start != nullptr ? start[j] : 0.0f);
        const float base = first ? first_base : out[j];
        const float v = base + acc[i][j];
        out[j] = (relu && v < 0.0f) ? 0.0f : v;
      }
    }
  }
};

}  // namespace

void gemm_f32_fma_k256_packed_4x16_scalar(const PackedGemmArgs& args, const GemmRange& range) {
  packed_gemm_driver<PortableMicro<4, 16>, ALayout::kKMajor>(args, range);
}

void gemm_f32_fma_k256_packed_4x8_scalar(const PackedGemmArgs& args, const GemmRange& range) {
  packed_gemm_driver<PortableMicro<4, 8>, ALayout::kKMajor>(args, range);
}

void conv2d_f32_fma_k256_implicit_4x16_scalar(const ConvGemmArgs& args, const ConvRange& range, float* panel) {
  conv_gemm_driver<PortableMicro<4, 16>>(args, range, panel);
}

}  // namespace i2a::kernels
