// AMX-BF16 packed GEMM on the bf16 panels of packed_gemm_bf16.h, compiled
// with -mamx-tile -mamx-bf16 -mavx512f -mavx512bf16 (per-file flags) and
// installed only where CPUID reports AMX-TILE and AMX-BF16 and Linux grants
// the tile state (arch_prctl ARCH_REQ_XCOMP_PERM), see dispatch.cpp.
//
// Arithmetic: the dp2_k256 block structure (c = bias; per 256-k block a sum
// from zero; c = c + block; ReLU), but inside a block the sum of the exact
// bf16 products is TDPBF16PS's, whose rounding order Intel does not specify
// (measured: it is not VDPBF16PS's pair-by-pair order). So this variant is
// within a bound of the scalar reference, not bit-equal:
//   |C_amx - C_ref| <= 2 * (pairs + 2) * 2^-24 * sum_k |a_k b_k|
// (two orders of the same float sum; tested). Each element depends only on
// its own row and column, so any split of the output gives the same bits.
//
// Macro tile 32 x 32: four 16 x 16 float C tiles (tmm0-3), two A tiles of
// 16 rows x 32 bf16 (tmm4-5), two B tiles of 16 pairs x 16 columns (tmm6-7),
// four TDPBF16PS per 32 k. A's rows are converted (VCVTNE2PS2BF16, the
// reference's rounding) into a zero-padded local block once per row tile and
// 256-k block; a partial last chunk of B pairs is copied zero-padded.
#include <immintrin.h>

#include <algorithm>
#include <cstring>

#include "kernels/gemm/packed_gemm_bf16.h"

#if defined(__linux__)
#include <sys/syscall.h>
#include <unistd.h>
#endif

namespace i2a::kernels {
namespace {

constexpr int64_t kNR = 32;
constexpr int64_t kRows = 32;             // rows per macro tile
constexpr int64_t kBlockK = 256;          // the contract's block
constexpr int64_t kChunkPairs = 16;       // pairs per TDPBF16PS
constexpr int64_t kARowBytes = kBlockK * 2;  // one converted A row of a block

struct alignas(64) TileConfig {
  uint8_t palette = 1;
  uint8_t start_row = 0;
  uint8_t reserved[14] = {};
  uint16_t colsb[16] = {};
  uint8_t rows[16] = {};
};

void load_config() {
  TileConfig cfg;
  for (int t = 0; t < 8; ++t) {
    cfg.colsb[t] = 64;
    cfg.rows[t] = 16;
  }
  _tile_loadconfig(&cfg);
}

// Rows [0, rows) of A's block (kc floats each) into bf16, zero-padded to
// kRows rows and to whole 32-k chunks.
void convert_block(const float* a, int64_t lda, int rows, int64_t kc, uint16_t* dst) {
  const int64_t padded = (kc + 31) / 32 * 32;
  for (int i = 0; i < kRows; ++i) {
    uint16_t* out = dst + i * kBlockK;
    for (int64_t k = 0; k < padded; k += 32) {
      const int64_t left = i < rows ? std::min<int64_t>(32, kc - k) : 0;
      const __mmask16 lo_mask = static_cast<__mmask16>(left >= 16 ? 0xffffu : left > 0 ? (1u << left) - 1u : 0u);
      const __mmask16 hi_mask =
          static_cast<__mmask16>(left >= 32 ? 0xffffu : left > 16 ? (1u << (left - 16)) - 1u : 0u);
      const float* src = a + i * lda + k;
      const __m512 lo = _mm512_maskz_loadu_ps(lo_mask, i < rows ? src : a);
      const __m512 hi = _mm512_maskz_loadu_ps(hi_mask, i < rows ? src + 16 : a);
      _mm512_storeu_si512(out + k, reinterpret_cast<__m512i>(_mm512_cvtne2ps_pbh(hi, lo)));
    }
  }
}

}  // namespace

bool amx_bf16_permitted() {
#if defined(__linux__)
  constexpr long kArchReqXcompPerm = 0x1023;
  constexpr long kXfeatureXtiledata = 18;
  static const bool granted = syscall(SYS_arch_prctl, kArchReqXcompPerm, kXfeatureXtiledata) == 0;
  return granted;
#else
  return false;
#endif
}

void gemm_bf16_amx_k256_packed_32x32_amx(const PackedGemmBf16Args& g, const GemmRange& r) {
  const int64_t m_end = std::min(r.m_end, g.M), n_end = std::min(r.n_end, g.N);
  const int64_t kp = (g.K + 1) / 2 * 2;
  if (g.K == 0) {
    for (int64_t m = r.m_begin; m < m_end; ++m)
      for (int64_t n = r.n_begin; n < n_end; ++n) {
        const float v = g.bias_n != nullptr ? g.bias_n[n] : 0.0f;
        g.c[m * g.ldc + n] = (g.relu && v < 0.0f) ? 0.0f : v;
      }
    return;
  }
  alignas(64) uint16_t a_block[kRows * kBlockK];
  alignas(64) uint16_t b_tail[kChunkPairs * kNR * 2];
  alignas(64) float acc[kRows * kNR];
  load_config();
  for (int64_t k0 = 0; k0 < g.K; k0 += kBlockK) {
    const int64_t kc = std::min(kBlockK, g.K - k0);
    const int64_t pairs = (kc + 1) / 2;
    const bool first = k0 == 0;
    const bool relu = g.relu && k0 + kc == g.K;
    for (int64_t m0 = r.m_begin; m0 < m_end; m0 += kRows) {
      const int rows = static_cast<int>(std::min<int64_t>(kRows, m_end - m0));
      convert_block(g.a + m0 * g.lda + k0, g.lda, rows, kc, a_block);
      for (int64_t n0 = r.n_begin; n0 < n_end; n0 += kNR) {
        const int64_t nv = std::min<int64_t>(kNR, n_end - n0);
        const uint16_t* panel = g.bp + n0 * kp + (k0 / 2) * 2 * kNR;
        _tile_zero(0);
        _tile_zero(1);
        _tile_zero(2);
        _tile_zero(3);
        for (int64_t q = 0; q < pairs; q += kChunkPairs) {
          const uint16_t* b = panel + q * 2 * kNR;
          if (q + kChunkPairs > pairs) {  // the panel ends inside this chunk: zero-padded copy
            const size_t have = static_cast<size_t>((pairs - q) * 2 * kNR);
            std::memcpy(b_tail, b, have * sizeof(uint16_t));
            std::memset(b_tail + have, 0, sizeof(b_tail) - have * sizeof(uint16_t));
            b = b_tail;
          }
          _tile_loadd(4, a_block + q * 2, kARowBytes);
          _tile_loadd(5, a_block + 16 * kBlockK + q * 2, kARowBytes);
          _tile_loadd(6, b, kNR * 4);
          _tile_loadd(7, b + 32, kNR * 4);
          _tile_dpbf16ps(0, 4, 6);
          _tile_dpbf16ps(1, 4, 7);
          _tile_dpbf16ps(2, 5, 6);
          _tile_dpbf16ps(3, 5, 7);
        }
        _tile_stored(0, acc, kNR * 4);
        _tile_stored(1, acc + 16, kNR * 4);
        _tile_stored(2, acc + 16 * kNR, kNR * 4);
        _tile_stored(3, acc + 16 * kNR + 16, kNR * 4);
        // c = (bias or 0 | c) + block, ReLU: one add per element, masked to
        // the columns of the range.
        const __m512 zero = _mm512_setzero_ps();
        for (int64_t j = 0; j < kNR; j += 16) {
          const int64_t left = nv - j;
          if (left <= 0) break;
          const __mmask16 mask = static_cast<__mmask16>(left >= 16 ? 0xffffu : (1u << left) - 1u);
          const __m512 bias = first && g.bias_n != nullptr ? _mm512_maskz_loadu_ps(mask, g.bias_n + n0 + j) : zero;
          for (int i = 0; i < rows; ++i) {
            float* out = g.c + (m0 + i) * g.ldc + n0 + j;
            const __m512 base = first ? bias : _mm512_maskz_loadu_ps(mask, out);
            __m512 v = _mm512_add_ps(base, _mm512_load_ps(acc + i * kNR + j));
            if (relu) v = _mm512_mask_blend_ps(_mm512_cmp_ps_mask(v, zero, _CMP_LT_OQ), v, zero);
            _mm512_mask_storeu_ps(out, mask, v);
          }
        }
      }
    }
  }
  _tile_release();
}

}  // namespace i2a::kernels
