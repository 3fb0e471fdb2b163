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
// A micro-kernel class provides kMR, kNR, for ALayout::kRows
//   static void copy_row(const float* src, int64_t n, float* dst);
// and
//   template <int R, ALayout L> static void tile(int64_t kc, const float* a, int64_t lda,
//       const float* bp, float* c, int64_t ldc, const float* start,
//       const float* start_m, bool first, bool relu, int64_t nv);
// computing R rows x kNR columns over kc k steps (bp: kc x kNR, row stride
// kNR; A element (i, k) at a_at<L, kMR>(a, lda, i, k)); the first block starts from start_m[i] (per row) if given, else
// start[j] (per column) if given, else 0; relu only on the last block;
// kMasksColumns: the micro-kernel reads and writes only C's first nv <= kNR
// columns (otherwise it is called with nv = kNR on a local tile).
//
// conv_gemm_driver runs the same loop nest for the implicit-GEMM
// convolution (conv_gemm.h), packing each column panel from the image.
#include <algorithm>
#include <cstring>
#include <utility>

namespace {

constexpr int64_t kKBlock = 256;

// Where a micro-kernel finds A's element (i, k) of the current row tile and
// k block:
//   kInPlace: A itself, rows lda apart (a runtime stride: the micro-kernel
//             needs one address register per row, which spills on x86-64);
//   kKMajor:  a packed tile, (i, k) at a[k * MR + i] (a transposing copy);
//   kRows:    the rows copied to a local buffer kARowsLd floats apart, a
//             compile-time stride, so every broadcast is one base register
//             plus a constant offset (a straight vector copy, no transpose).
enum class ALayout { kInPlace, kKMajor, kRows };
// 256 + 16 floats: consecutive rows do not all fall into one L1 set.
constexpr int64_t kARowsLd = kKBlock + 16;

template <ALayout L, int MR>
inline const float* a_at(const float* a, int64_t lda, int i, int64_t k) {
  if constexpr (L == ALayout::kKMajor) return a + k * MR + i;
  if constexpr (L == ALayout::kRows) return a + i * kARowsLd + k;
  return a + i * lda + k;
}

template <class Micro, ALayout L, int... I>
inline void tile_rows(int rows, std::integer_sequence<int, I...>, int64_t kc, const float* a, int64_t lda,
                      const float* bp, float* c, int64_t ldc, const float* start, const float* start_m, bool first,
                      bool relu, int64_t nv) {
  (void)((rows == I + 1
              ? (Micro::template tile<I + 1, L>(kc, a, lda, bp, c, ldc, start, start_m, first, relu, nv), true)
              : false) ||
         ...);
}

// One row tile over a packed kc x NR panel; nv < NR columns are stored by
// the micro-kernel under a lane mask where it can (kMasksColumns), else go
// through a local tile, so that nothing outside C's range is read or
// written.
template <class Micro, ALayout L>
inline void run_tile(int rows, int64_t nv, int64_t kc, const float* a, int64_t lda, const float* bp, float* c,
                     int64_t ldc, const float* start, const float* start_m, bool first, bool relu) {
  constexpr int MR = Micro::kMR;
  constexpr int NR = Micro::kNR;
  if (nv == NR || Micro::kMasksColumns) {
    tile_rows<Micro, L>(rows, std::make_integer_sequence<int, MR>{}, kc, a, lda, bp, c, ldc, start, start_m, first,
                        relu, nv);
    return;
  }
  alignas(64) float c_tmp[MR * NR];
  const size_t bytes = static_cast<size_t>(nv) * sizeof(float);
  if (!first)
    for (int i = 0; i < rows; ++i) std::memcpy(c_tmp + i * NR, c + i * ldc, bytes);
  tile_rows<Micro, L>(rows, std::make_integer_sequence<int, MR>{}, kc, a, lda, bp, c_tmp, NR, start, start_m,
                      first, relu, NR);
  for (int i = 0; i < rows; ++i) std::memcpy(c + i * ldc, c_tmp + i * NR, bytes);
}

// k block -> row tile (A copied once per tile and block for kKMajor /
// kRows) -> column panel.
template <class Micro, ALayout L>
void packed_gemm_loops(const i2a::kernels::PackedGemmArgs& g, const i2a::kernels::GemmRange& r, int64_t m_end,
                       int64_t n_end) {
  constexpr int MR = Micro::kMR;
  constexpr int NR = Micro::kNR;
  alignas(64) float start_tmp[NR];
  alignas(64) float a_tile[L == ALayout::kInPlace ? 1 : MR * kARowsLd];
  for (int64_t k0 = 0; k0 < g.K; k0 += kKBlock) {
    const int64_t kc = std::min(kKBlock, g.K - k0);
    const bool first = k0 == 0;
    const bool relu = g.relu && k0 + kc == g.K;
    for (int64_t m0 = r.m_begin; m0 < m_end; m0 += MR) {
      const int rows = static_cast<int>(std::min<int64_t>(MR, m_end - m0));
      const float* a = g.a + m0 * g.lda + k0;
      if constexpr (L == ALayout::kKMajor) {
        for (int i = 0; i < rows; ++i)
          for (int64_t k = 0; k < kc; ++k) a_tile[k * MR + i] = a[i * g.lda + k];
        a = a_tile;
      } else if constexpr (L == ALayout::kRows) {
        // The ISA's vector copy: GCC turns a plain loop into `rep movsq`,
        // whose start-up cost per row was ~8 % of a 12 x 32 x 256 tile.
        for (int i = 0; i < rows; ++i) Micro::copy_row(a + i * g.lda, kc, a_tile + i * kARowsLd);
        a = a_tile;
      }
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
        run_tile<Micro, L>(rows, nv, kc, a, g.lda, g.bp + n0 * g.K + k0 * NR, g.c + m0 * g.ldc + n0, g.ldc, start,
                           nullptr, first, relu);
      }
    }
  }
}

// A's layout per call: kWide when the range has at least kMinPanelsForWide
// column panels to amortise the copy over, else kNarrow. Measured with
// bench_gemm_kernels (CPU time, docs/kernels.md): the AVX-512 12 x 32 tile
// is fastest from a row copy (kRows) at every model shape (in place it
// spilled its 12 row offsets); the 16 x 16 tile packs k-major from a few
// panels on, but on one panel (attention values, N = 15) the transposing
// copy costs as much as the FMAs, so it reads A in place there.
template <class Micro, ALayout kWide, ALayout kNarrow = kWide, int kMinPanelsForWide = 0>
void packed_gemm_driver(const i2a::kernels::PackedGemmArgs& g, const i2a::kernels::GemmRange& r) {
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
  const int64_t panels = (n_end - r.n_begin + NR - 1) / NR;
  if (panels >= kMinPanelsForWide)
    packed_gemm_loops<Micro, kWide>(g, r, m_end, n_end);
  else
    packed_gemm_loops<Micro, kNarrow>(g, r, m_end, n_end);
}

// Pack: the column-panel packer (pack_conv_panel's signature and floats;
// the ISA's vector packer where there is one).
// W's rows are read in place (stride K): a row copy as in packed_gemm_loops
// would be made once per pixel panel, and measured slower at every backbone
// shape (bench_gemm_kernels --only conv: 13-70 % more CPU time).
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
        run_tile<Micro, ALayout::kInPlace>(rows, nv, kc, g.w + m0 * K + k0, K, panel, g.y + m0 * P + p0, P, nullptr,
                                           start_m, first, relu);
      }
    }
  }
}

}  // namespace
