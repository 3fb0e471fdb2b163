// AVX-512F packed micro-kernels (contract in packed_gemm.h), compiled with
// -mavx512f -mfma (per-file flags, kernels/CMakeLists.txt) and selected only
// when the CPU and OS support AVX-512 (dispatch.cpp).
//   12 x 32: 24 zmm accumulators, 2 panel loads + 12 broadcasts per k
//            (weights: N = 120, 240, 360 are 94 % full panels);
//   16 x 16: 16 accumulators, for N <= 16 (attention values, head dim 15).
// Each lane performs the portable kernel's operations (one FMA per k from
// zero, start + acc or C + acc per 256-k block, ReLU by compare-and-select),
// so the bits are identical.
#include <immintrin.h>

#include <algorithm>

#include "kernels/conv2d/conv_gemm.h"
#include "kernels/gemm/packed_gemm.h"
#include "kernels/gemm/packed_gemm_driver.inc"
#include "kernels/conv2d/conv_pack_vector.inc"

namespace i2a::kernels {
namespace {

template <int MRmax, int NV>
struct Avx512Micro {
  static constexpr int kMR = MRmax;
  static constexpr int kNR = 16 * NV;
  static constexpr bool kMasksColumns = true;  // C's partial panels by lane masks
  static void copy_row(const float* src, int64_t n, float* dst) {
    int64_t k = 0;
    for (; k + 16 <= n; k += 16) _mm512_store_ps(dst + k, _mm512_loadu_ps(src + k));
    if (k < n) {
      const __mmask16 m = static_cast<__mmask16>((1u << (n - k)) - 1u);
      _mm512_mask_storeu_ps(dst + k, m, _mm512_maskz_loadu_ps(m, src + k));
    }
  }
  // L: where A's elements are (packed_gemm_driver.inc, a_at).
  template <int R, ALayout L>
  static void tile(int64_t kc, const float* a, int64_t lda, const float* bp, float* c, int64_t ldc,
                   const float* start, const float* start_m, bool first, bool relu, int64_t nv) {
    __m512 acc[R][NV];
    for (int i = 0; i < R; ++i)
      for (int j = 0; j < NV; ++j) acc[i][j] = _mm512_setzero_ps();
    for (int64_t k = 0; k < kc; ++k) {
      __m512 b[NV];
      for (int j = 0; j < NV; ++j) b[j] = _mm512_loadu_ps(bp + k * kNR + 16 * j);
      for (int i = 0; i < R; ++i) {
        const __m512 av = _mm512_set1_ps(*a_at<L, kMR>(a, lda, i, k));
        for (int j = 0; j < NV; ++j) acc[i][j] = _mm512_fmadd_ps(av, b[j], acc[i][j]);
      }
    }
    const __m512 zero = _mm512_setzero_ps();
    // Lanes of C inside the range (a partial panel: nv < kNR); masked-off
    // lanes are never accessed.
    __mmask16 lanes[NV];
    for (int j = 0; j < NV; ++j) {
      const int64_t n = std::clamp<int64_t>(nv - 16 * j, 0, 16);
      lanes[j] = static_cast<__mmask16>((1u << n) - 1u);
    }
    __m512 s[NV];
    for (int j = 0; j < NV; ++j) s[j] = start != nullptr ? _mm512_loadu_ps(start + 16 * j) : zero;
    for (int i = 0; i < R; ++i) {
      float* out = c + i * ldc;
      for (int j = 0; j < NV; ++j) {
        const __m512 base = first ? (start_m != nullptr ? _mm512_set1_ps(start_m[i]) : s[j])
                                  : _mm512_maskz_loadu_ps(lanes[j], out + 16 * j);
        __m512 v = _mm512_add_ps(base, acc[i][j]);
        if (relu) v = _mm512_mask_blend_ps(_mm512_cmp_ps_mask(v, zero, _CMP_LT_OQ), v, zero);
        _mm512_mask_storeu_ps(out + 16 * j, lanes[j], v);
      }
    }
  }
};

struct Avx512Lanes {
  static constexpr int kLanes = 16;
  using Vec = __m512;
  static Vec zero() { return _mm512_setzero_ps(); }
  // A zero-masked load OR-ed in (not a merge into acc): the loads of one
  // panel row stay independent of each other.
  static Vec load_or(Vec acc, const float* p, uint32_t lanes) {
    const __m512 v = _mm512_maskz_loadu_ps(static_cast<__mmask16>(lanes), p);  // vorps needs AVX512DQ
    return _mm512_castsi512_ps(_mm512_or_si512(_mm512_castps_si512(acc), _mm512_castps_si512(v)));
  }
  static void store(float* p, Vec v) { _mm512_storeu_ps(p, v); }
};

}  // namespace

void pack_conv_panel_avx512(const ConvGemmArgs& g, int64_t k0, int64_t kc, int64_t p0, int64_t nv, int64_t nr,
                            float* dst) {
  pack_conv_panel_vector<Avx512Lanes>(g, k0, kc, p0, nv, nr, dst);
}

void gemm_f32_fma_k256_packed_12x32_avx512(const PackedGemmArgs& args, const GemmRange& range) {
  packed_gemm_driver<Avx512Micro<12, 2>, ALayout::kRows>(args, range);
}

void gemm_f32_fma_k256_packed_16x16_avx512(const PackedGemmArgs& args, const GemmRange& range) {
  packed_gemm_driver<Avx512Micro<16, 1>, ALayout::kKMajor, ALayout::kInPlace, 3>(args, range);
}

void conv2d_f32_fma_k256_implicit_12x32_avx512(const ConvGemmArgs& args, const ConvRange& range, float* panel) {
  conv_gemm_driver<Avx512Micro<12, 2>, &pack_conv_panel_avx512>(args, range, panel);
}

}  // namespace i2a::kernels
