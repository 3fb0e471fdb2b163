// AVX512-BF16 packed micro-kernel of the bf16 contract (packed_gemm_bf16.h),
// compiled with -mavx512f -mavx512bf16 (per-file flags) and installed only
// when the CPU reports avx512_bf16 (dispatch.cpp).
//   12 x 32: 24 zmm accumulators; per pair of k two panel loads, 12
//   broadcasts of A's converted pair and 24 VDPBF16PS (2 multiply-adds per
//   lane each: twice the fp32 kernel's work per instruction).
// A's row tile is converted to bf16 once per 256-k block (VCVTNE2PS2BF16,
// the reference's rounding) and reused across every column panel.
#include <immintrin.h>

#include <algorithm>
#include <cstring>
#include <utility>

#include "kernels/gemm/packed_gemm_bf16.h"

namespace i2a::kernels {
namespace {

constexpr int kMR = 12;
constexpr int kNR = 32;
constexpr int64_t kPairsPerBlock = 128;  // 256 k

__m512bh as_bh(__m512i v) { return reinterpret_cast<__m512bh>(v); }

// Converts n floats (n <= 2 * kPairsPerBlock) to bf16 pairs; an odd tail
// gets a zero partner.
void convert_row(const float* src, int64_t n, uint32_t* dst) {
  for (int64_t k = 0; k < n; k += 32) {
    const int64_t left = std::min<int64_t>(32, n - k);
    const __mmask16 lo_mask = static_cast<__mmask16>(left >= 16 ? 0xffffu : (1u << left) - 1u);
    const __mmask16 hi_mask = static_cast<__mmask16>(left >= 32 ? 0xffffu : left > 16 ? (1u << (left - 16)) - 1u : 0u);
    const __m512 lo = _mm512_maskz_loadu_ps(lo_mask, src + k);
    const __m512 hi = _mm512_maskz_loadu_ps(hi_mask, src + k + 16);
    const __m512bh v = _mm512_cvtne2ps_pbh(hi, lo);
    _mm512_storeu_si512(dst + k / 2, reinterpret_cast<__m512i>(v));
  }
}

// R rows x 32 columns over qc pairs; a: R rows of kPairsPerBlock words.
template <int R>
void tile(int64_t qc, const uint32_t* a, const uint16_t* bp, float* c, int64_t ldc, const float* start, bool first,
          bool relu) {
  __m512 acc[R][2];
  for (int i = 0; i < R; ++i) acc[i][0] = acc[i][1] = _mm512_setzero_ps();
  for (int64_t q = 0; q < qc; ++q) {
    const __m512bh b0 = as_bh(_mm512_loadu_si512(bp + q * 2 * kNR));
    const __m512bh b1 = as_bh(_mm512_loadu_si512(bp + q * 2 * kNR + 32));
    for (int i = 0; i < R; ++i) {
      const __m512bh av = as_bh(_mm512_set1_epi32(static_cast<int>(a[i * kPairsPerBlock + q])));
      acc[i][0] = _mm512_dpbf16_ps(acc[i][0], av, b0);
      acc[i][1] = _mm512_dpbf16_ps(acc[i][1], av, b1);
    }
  }
  const __m512 zero = _mm512_setzero_ps();
  const __m512 s0 = start != nullptr ? _mm512_loadu_ps(start) : zero;
  const __m512 s1 = start != nullptr ? _mm512_loadu_ps(start + 16) : zero;
  for (int i = 0; i < R; ++i) {
    float* out = c + i * ldc;
    __m512 v0 = _mm512_add_ps(first ? s0 : _mm512_loadu_ps(out), acc[i][0]);
    __m512 v1 = _mm512_add_ps(first ? s1 : _mm512_loadu_ps(out + 16), acc[i][1]);
    if (relu) {
      v0 = _mm512_mask_blend_ps(_mm512_cmp_ps_mask(v0, zero, _CMP_LT_OQ), v0, zero);
      v1 = _mm512_mask_blend_ps(_mm512_cmp_ps_mask(v1, zero, _CMP_LT_OQ), v1, zero);
    }
    _mm512_storeu_ps(out, v0);
    _mm512_storeu_ps(out + 16, v1);
  }
}

template <int... I>
void tile_rows(int rows, std::integer_sequence<int, I...>, int64_t qc, const uint32_t* a, const uint16_t* bp, float* c,
               int64_t ldc, const float* start, bool first, bool relu) {
  (void)((rows == I + 1 ? (tile<I + 1>(qc, a, bp, c, ldc, start, first, relu), true) : false) || ...);
}

}  // namespace

void gemm_bf16_dp2_k256_packed_12x32_avx512bf16(const PackedGemmBf16Args& g, const GemmRange& r) {
  const int64_t m_end = std::min(r.m_end, g.M), n_end = std::min(r.n_end, g.N);
  const int64_t kp = (g.K + 1) / 2 * 2;
  alignas(64) uint32_t a_rows[kMR * kPairsPerBlock];
  alignas(64) float c_tmp[kMR * kNR];
  alignas(64) float start_tmp[kNR];
  if (g.K == 0) {
    for (int64_t m = r.m_begin; m < m_end; ++m)
      for (int64_t n = r.n_begin; n < n_end; ++n) {
        const float v = g.bias_n != nullptr ? g.bias_n[n] : 0.0f;
        g.c[m * g.ldc + n] = (g.relu && v < 0.0f) ? 0.0f : v;
      }
    return;
  }
  for (int64_t k0 = 0; k0 < g.K; k0 += 2 * kPairsPerBlock) {
    const int64_t kc = std::min(2 * kPairsPerBlock, g.K - k0);
    const int64_t qc = (kc + 1) / 2;
    const bool first = k0 == 0;
    const bool relu = g.relu && k0 + kc == g.K;
    for (int64_t m0 = r.m_begin; m0 < m_end; m0 += kMR) {
      const int rows = static_cast<int>(std::min<int64_t>(kMR, m_end - m0));
      for (int i = 0; i < rows; ++i) convert_row(g.a + (m0 + i) * g.lda + k0, kc, a_rows + i * kPairsPerBlock);
      for (int64_t n0 = r.n_begin; n0 < n_end; n0 += kNR) {
        const int64_t nv = std::min<int64_t>(kNR, n_end - n0);
        const uint16_t* bp = g.bp + n0 * kp + (k0 / 2) * 2 * kNR;
        const float* start = nullptr;
        if (g.bias_n != nullptr) {
          if (nv == kNR) {
            start = g.bias_n + n0;
          } else {
            for (int64_t j = 0; j < kNR; ++j) start_tmp[j] = j < nv ? g.bias_n[n0 + j] : 0.0f;
            start = start_tmp;
          }
        }
        float* c = g.c + m0 * g.ldc + n0;
        if (nv == kNR) {
          tile_rows(rows, std::make_integer_sequence<int, kMR>{}, qc, a_rows, bp, c, g.ldc, start, first, relu);
          continue;
        }
        // A partial panel goes through a local tile: nothing outside C's range is touched.
        const size_t bytes = static_cast<size_t>(nv) * sizeof(float);
        if (!first)
          for (int i = 0; i < rows; ++i) std::memcpy(c_tmp + i * kNR, c + i * g.ldc, bytes);
        tile_rows(rows, std::make_integer_sequence<int, kMR>{}, qc, a_rows, bp, c_tmp, kNR, start, first, relu);
        for (int i = 0; i < rows; ++i) std::memcpy(c + i * g.ldc, c_tmp + i * kNR, bytes);
      }
    }
  }
}

}  // namespace i2a::kernels
