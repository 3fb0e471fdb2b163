// The loops around a packed-GEMM micro-kernel (BLIS layering), written once
// and included by every ISA's file inside an anonymous namespace, so each
// instantiation is compiled with that file's flags only.
//
// Loop nest: column panel (NR) -> k block (kKBlock = 256, the contract's
// block, so the micro-kernel's zero-started register accumulator IS the
// block sum) -> row tile (MR). The first block stores start + acc (start =
// bias or 0), later ones C + acc, the last applies ReLU. Partial panels go
// through a local NR-wide tile; partial row tiles use a smaller MR.
//
// A micro-kernel class provides kMR, kNR and
//   template <int R> static void tile(int64_t kc, const float* a, int64_t lda,
//       const float* bp, float* c, int64_t ldc, const float* start,
//       bool first, bool relu);
// computing R rows x kNR columns over kc k steps (bp: kc x kNR, row stride
// kNR); start (kNR floats) or nullptr for 0; relu only on the last block.
#include <algorithm>
#include <cstring>
#include <utility>

namespace {

constexpr int64_t kKBlock = 256;

template <class Micro, int... I>
inline void tile_rows(int rows, std::integer_sequence<int, I...>, int64_t kc, const float* a, int64_t lda,
                      const float* bp, float* c, int64_t ldc, const float* start, bool first, bool relu) {
  (void)((rows == I + 1 ? (Micro::template tile<I + 1>(kc, a, lda, bp, c, ldc, start, first, relu), true) : false) ||
         ...);
}

template <class Micro>
void packed_gemm_driver(const i2a::kernels::PackedGemmArgs& g, const i2a::kernels::GemmRange& r) {
  constexpr int MR = Micro::kMR;
  constexpr int NR = Micro::kNR;
  const int64_t m_end = std::min(r.m_end, g.M);
  const int64_t n_end = std::min(r.n_end, g.N);
  if (g.K == 0) {  // c = bias (or 0), then ReLU
    for (int64_t m = r.m_begin; m < m_end; ++m)
      for (int64_t n = r.n_begin; n < n_end; ++n) {
        const float v = g.bias_n != nullptr ? g.bias_n[n] : 0.0f;
        g.c[m * g.ldc + n] = (g.relu && v < 0.0f) ? 0.0f : v;
      }
    return;
  }
  alignas(64) float start_tmp[NR];
  alignas(64) float c_tmp[MR * NR];
  for (int64_t n0 = r.n_begin; n0 < n_end; n0 += NR) {
    const int64_t nv = std::min<int64_t>(NR, n_end - n0);
    const float* panel = g.bp + n0 * g.K;
    const float* start = nullptr;
    if (g.bias_n != nullptr) {
      if (nv == NR) {
        start = g.bias_n + n0;
      } else {
        for (int64_t j = 0; j < NR; ++j) start_tmp[j] = j < nv ? g.bias_n[n0 + j] : 0.0f;
        start = start_tmp;
      }
    }
    for (int64_t k0 = 0; k0 < g.K; k0 += kKBlock) {
      const int64_t kc = std::min(kKBlock, g.K - k0);
      const bool first = k0 == 0;
      const bool relu = g.relu && k0 + kc == g.K;
      const float* bp = panel + k0 * NR;
      for (int64_t m0 = r.m_begin; m0 < m_end; m0 += MR) {
        const int rows = static_cast<int>(std::min<int64_t>(MR, m_end - m0));
        const float* a = g.a + m0 * g.lda + k0;
        float* c = g.c + m0 * g.ldc + n0;
        if (nv == NR) {
          tile_rows<Micro>(rows, std::make_integer_sequence<int, MR>{}, kc, a, g.lda, bp, c, g.ldc, start, first,
                           relu);
          continue;
        }
        const size_t bytes = static_cast<size_t>(nv) * sizeof(float);
        if (!first)
          for (int i = 0; i < rows; ++i) std::memcpy(c_tmp + i * NR, c + i * g.ldc, bytes);
        tile_rows<Micro>(rows, std::make_integer_sequence<int, MR>{}, kc, a, g.lda, bp, c_tmp, NR, start, first,
                         relu);
        for (int i = 0; i < rows; ++i) std::memcpy(c + i * g.ldc, c_tmp + i * NR, bytes);
      }
    }
  }
}

}  // namespace
