// The loops around a packed-GEMM micro-kernel (BLIS layering), written once
// and included by every ISA's file inside an anonymous namespace, so each
// instantiation is compiled with that file's flags only.
//
// Loop nest: k block (kKBlock = 256, the contract's block, so the
// micro-kernel's zero-started register accumulator IS the block sum) -> row
// tile (MR; A packed into a k-major tile once, or read in place: kPackAMinPanels) -> column panel (NR).
// The first block stores start + acc (start =
// bias or 0), later ones C + acc, the last applies ReLU. Partial panels go
// through a local NR-wide tile; partial row tiles use a smaller MR.
//
// A micro-kernel class provides kMR, kNR and
//   template <int R> static void tile(int64_t kc, const float* a, int64_t lda,
//       const float* bp, float* c, int64_t ldc, const float* start,
//       const float* start_m, bool first, bool relu);
// computing R rows x kNR columns over kc k steps (bp: kc x kNR, row stride
// kNR); the first block starts from start_m[i] (per row) if given, else
// start[j] (per column) if given, else 0; relu only on the last block.
//
// conv_gemm_driver runs the same loop nest for the implicit-GEMM
// convolution (conv_gemm.h), packing each column panel from the image.
#include <algorithm>
#include <cstring>
#include <utility>

namespace {

constexpr int64_t kKBlock = 256;

template <class Micro, bool kPackedA, int... I>
inline void tile_rows(int rows, std::integer_sequence<int, I...>, int64_t kc, const float* a, int64_t lda,
                      const float* bp, float* c, int64_t ldc, const float* start, const float* start_m, bool first,
                      bool relu) {
  (void)((rows == I + 1
              ? (Micro::template tile<I + 1, kPackedA>(kc, a, lda, bp, c, ldc, start, start_m, first, relu), true)
              : false) ||
         ...);
}

// One row tile over a packed kc x NR panel; nv < NR columns go through a
// local tile so that nothing outside C's range is read or written.
template <class Micro, bool kPackedA>
inline void run_tile(int rows, int64_t nv, int64_t kc, const float* a, int64_t lda, const float* bp, float* c,
                     int64_t ldc, const float* start, const float* start_m, bool first, bool relu) {
  constexpr int MR = Micro::kMR;
  constexpr int NR = Micro::kNR;
  if (nv == NR) {
    tile_rows<Micro, kPackedA>(rows, std::make_integer_sequence<int, MR>{}, kc, a, lda, bp, c, ldc, start, start_m,
                               first, relu);
    return;
  }
  alignas(64) float c_tmp[MR * NR];
  const size_t bytes = static_cast<size_t>(nv) * sizeof(float);
  if (!first)
    for (int i = 0; i < rows; ++i) std::memcpy(c_tmp + i * NR, c + i * ldc, bytes);
  tile_rows<Micro, kPackedA>(rows, std::make_integer_sequence<int, MR>{}, kc, a, lda, bp, c_tmp, NR, start, start_m,
                             first, relu);
  for (int i = 0; i < rows; ++i) std::memcpy(c + i * ldc, c_tmp + i * NR, bytes);
}

// kPackAMinPanels: A's row tile is packed k-major when the range has at
// least that many column panels to amortise the copy over (0: never, the
// micro-kernel broadcasts from A's rows in place). Measured with
// bench_gemm_kernels (CPU time, docs/kernels.md): the AVX-512 12 x 32 tile is
// faster from A in place at every model shape; the 16 x 16 tile spills its
// 16 row pointers, so packing pays from a few panels on, but on one panel
// (attention values, N = 15) the copy costs as much as the FMAs.
template <class Micro, int kPackAMinPanels = 1>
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
  // k block -> row tile (A packed once: element (i, k) at a_tile[k * MR + i],
  // so the micro-kernel broadcasts from one pointer) -> column panel.
  alignas(64) float start_tmp[NR];
  alignas(64) float a_tile[MR * kKBlock];
  const int64_t panels = (n_end - r.n_begin + NR - 1) / NR;
  const bool pack_a = kPackAMinPanels > 0 && panels >= kPackAMinPanels;
  for (int64_t k0 = 0; k0 < g.K; k0 += kKBlock) {
    const int64_t kc = std::min(kKBlock, g.K - k0);
    const bool first = k0 == 0;
    const bool relu = g.relu && k0 + kc == g.K;
    for (int64_t m0 = r.m_begin; m0 < m_end; m0 += MR) {
      const int rows = static_cast<int>(std::min<int64_t>(MR, m_end - m0));
      const float* a = g.a + m0 * g.lda + k0;
      if (pack_a)
        for (int i = 0; i < rows; ++i)
          for (int64_t k = 0; k < kc; ++k) a_tile[k * MR + i] = a[i * g.lda + k];
      for (int64_t n0 = r.n_begin; n0 < n_end; n0 += NR) {
        const int64_t nv = std::min<int64_t>(NR, n_end - n0);
        const float* start = nullptr;
        if (g.bias_n != nullptr) {
          if (nv == NR) {
            start = g.bias_n + n0;
          } else {
            for (int64_t j = 0; j < NR; ++j) start_tmp[j] = j < nv ? g.bias_n[n0 + j] : 0.0f;
            start = start_tmp;
          }
        }
        if (pack_a)
          run_tile<Micro, true>(rows, nv, kc, a_tile, MR, g.bp + n0 * g.K + k0 * NR, g.c + m0 * g.ldc + n0, g.ldc,
                                start, nullptr, first, relu);
        else
          run_tile<Micro, false>(rows, nv, kc, a, g.lda, g.bp + n0 * g.K + k0 * NR, g.c + m0 * g.ldc + n0, g.ldc,
                                 start, nullptr, first, relu);
      }
    }
  }
}

// Pack: the column-panel packer (pack_conv_panel's signature and floats;
// the ISA's vector packer where there is one).
template <class Micro, auto Pack = &i2a::kernels::pack_conv_panel>
void conv_gemm_driver(const i2a::kernels::ConvGemmArgs& g, const i2a::kernels::ConvRange& r, float* panel) {
  constexpr int MR = Micro::kMR;
  constexpr int NR = Micro::kNR;
  const int64_t K = g.geo.channels * g.geo.kernel * g.geo.kernel;
  const int64_t P = g.geo.out_height() * g.geo.out_width();
  const int64_t m_end = std::min(r.m_end, g.cout);
  const int64_t p_end = std::min(r.p_end, P);
  for (int64_t p0 = r.p_begin; p0 < p_end; p0 += NR) {
    const int64_t nv = std::min<int64_t>(NR, p_end - p0);
    for (int64_t k0 = 0; k0 < K; k0 += kKBlock) {
      const int64_t kc = std::min(kKBlock, K - k0);
      const bool first = k0 == 0;
      const bool relu = g.relu && k0 + kc == K;
      Pack(g, k0, kc, p0, nv, NR, panel);
      for (int64_t m0 = r.m_begin; m0 < m_end; m0 += MR) {
        const int rows = static_cast<int>(std::min<int64_t>(MR, m_end - m0));
        const float* start_m = g.bias != nullptr ? g.bias + m0 : nullptr;
        // Without a bias the rows start from 0 (start = start_m = nullptr).
        run_tile<Micro, false>(rows, nv, kc, g.w + m0 * K + k0, K, panel, g.y + m0 * P + p0, P, nullptr, start_m,
                               first, relu);
      }
    }
  }
}

}  // namespace
