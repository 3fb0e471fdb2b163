// AVX2 + FMA packed micro-kernels (contract in packed_gemm.h), compiled with
// -mavx2 -mfma (per-file flags) and selected only on CPUs with both.
//   6 x 16: 12 ymm accumulators, 2 panel loads + 6 broadcasts per k;
//   12 x 8: 12 accumulators, for N <= 8 per panel (attention values).
// Same per-lane operations as the portable kernel, hence the same bits.
#include <immintrin.h>

#include "kernels/conv2d/conv_gemm.h"
#include "kernels/gemm/packed_gemm.h"
#include "kernels/gemm/packed_gemm_driver.inc"
#include "kernels/conv2d/conv_pack_vector.inc"

namespace i2a::kernels {
namespace {

template <int MRmax, int NV>
struct Avx2Micro {
  static constexpr int kMR = MRmax;
  static constexpr int kNR = 8 * NV;
  static constexpr bool kMasksColumns = false;
  static void copy_row(const float* src, int64_t n, float* dst) {
    int64_t k = 0;
    for (; k + 8 <= n; k += 8) _mm256_store_ps(dst + k, _mm256_loadu_ps(src + k));
    for (; k < n; ++k) dst[k] = src[k];
  }
  // L: where A's elements are (packed_gemm_driver.inc, a_at).
  template <int R, ALayout L>
  static void tile(int64_t kc, const float* a, int64_t lda, const float* bp, float* c, int64_t ldc,
                   const float* start, const float* start_m, bool first, bool relu, int64_t nv) {
    (void)nv;  // always kNR: partial panels go through the driver's local tile
    __m256 acc[R][NV];
    for (int i = 0; i < R; ++i)
      for (int j = 0; j < NV; ++j) acc[i][j] = _mm256_setzero_ps();
    for (int64_t k = 0; k < kc; ++k) {
      __m256 b[NV];
      for (int j = 0; j < NV; ++j) b[j] = _mm256_loadu_ps(bp + k * kNR + 8 * j);
      for (int i = 0; i < R; ++i) {
        const __m256 av = _mm256_broadcast_ss(a_at<L, kMR>(a, lda, i, k));
        for (int j = 0; j < NV; ++j) acc[i][j] = _mm256_fmadd_ps(av, b[j], acc[i][j]);
      }
    }
    const __m256 zero = _mm256_setzero_ps();
    __m256 s[NV];
    for (int j = 0; j < NV; ++j) s[j] = start != nullptr ? _mm256_loadu_ps(start + 8 * j) : zero;
    for (int i = 0; i < R; ++i) {
      float* out = c + i * ldc;
      for (int j = 0; j < NV; ++j) {
        const __m256 base = first ? (start_m != nullptr ? _mm256_set1_ps(start_m[i]) : s[j]) : _mm256_loadu_ps(out + 8 * j);
        __m256 v = _mm256_add_ps(base, acc[i][j]);
        if (relu) v = _mm256_blendv_ps(v, zero, _mm256_cmp_ps(v, zero, _CMP_LT_OQ));
        _mm256_storeu_ps(out + 8 * j, v);
      }
    }
  }
};

struct Avx2Lanes {
  static constexpr int kLanes = 8;
  using Vec = __m256;
  static Vec zero() { return _mm256_setzero_ps(); }
  // vmaskmovps: masked-off lanes read as 0 and are never accessed.
  static Vec load_or(Vec acc, const float* p, uint32_t lanes) {
    const __m256i bit = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
    const __m256i on = _mm256_cmpeq_epi32(_mm256_and_si256(_mm256_set1_epi32(static_cast<int>(lanes)), bit), bit);
    return _mm256_or_ps(acc, _mm256_maskload_ps(p, on));
  }
  static void store(float* p, Vec v) { _mm256_storeu_ps(p, v); }
};

}  // namespace

void pack_conv_panel_avx2(const ConvGemmArgs& g, int64_t k0, int64_t kc, int64_t p0, int64_t nv, int64_t nr,
                          float* dst) {
  pack_conv_panel_vector<Avx2Lanes>(g, k0, kc, p0, nv, nr, dst);
}

void gemm_f32_fma_k256_packed_6x16_avx2(const PackedGemmArgs& args, const GemmRange& range) {
  packed_gemm_driver<Avx2Micro<6, 2>, ALayout::kRows>(args, range);
}

void gemm_f32_fma_k256_packed_12x8_avx2(const PackedGemmArgs& args, const GemmRange& range) {
  packed_gemm_driver<Avx2Micro<12, 1>, ALayout::kKMajor>(args, range);
}

void conv2d_f32_fma_k256_implicit_6x16_avx2(const ConvGemmArgs& args, const ConvRange& range, float* panel) {
  conv_gemm_driver<Avx2Micro<6, 2>, &pack_conv_panel_avx2>(args, range, panel);
}

}  // namespace i2a::kernels
