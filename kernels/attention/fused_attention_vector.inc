// Body of the vector fused-attention variants (contract in
// fused_attention.h), included after softmax_vector.inc (Vec, load, store)
// and softmax_exp_vector.inc (exp_nonpositive_fma_v, with the ISA's
// `fmadd`) inside the same anonymous namespace, with `splat(x)` defined by
// the including file as the ISA's broadcast (not `F{} + x`: without
// -ffast-math that addition must be kept, +0 + -0 being +0: one more
// instruction per FMA). Lane l of every vector is
// query row r0 + l, so each lane performs the scalar kernel's operations on
// its row in the scalar kernel's order, hence the same bits:
//  - scores: per key, one FMA chain over d from +0 (q^T of the tile from
//    L1, the key's element broadcast); kKeys keys' chains interleaved;
//  - the row maximum: lane-wise over the keys (order-independent for finite
//    values; a ±0 tie changes no exponential);
//  - the sum: sixteen accumulators, key j into accumulator j % 16 in j
//    order, then the contract's tree as vector adds;
//  - values: per output column i, per block of 256 keys an FMA chain from
//    +0 (the exponential vector times the value broadcast), c = c + block;
//    columns are swept kCols at a time (kCols accumulators in registers).
// Lanes beyond the tile's rows compute on zero queries and are not stored.
#include <algorithm>
#include <limits>

namespace {

// Scores of keys [0, s) for the tile: tile[j * W + l] = q_{r0+l} . k_j;
// returns the lane-wise maximum. kKeys chains in flight: at least the FMA
// latency times the FMA ports (4 x 2). 8 everywhere: 16 on AVX-512 (and 12
// on AVX2) measured slower or the same (bench_attention_kernels: 411 x 411
// 140 -> 194 us), the 16 strided key rows costing address registers.
template <int W, int kKeys>
inline typename Vec<W>::F fused_scores(const float* qt, const float* k, int64_t ldk, int64_t s, int64_t hd,
                                       float* tile) {
  using F = typename Vec<W>::F;
  F mx = splat(-std::numeric_limits<float>::infinity());
  int64_t j = 0;
  for (; j + kKeys <= s; j += kKeys) {
    F acc[kKeys] = {};
    const float* kj = k + j * ldk;
    for (int64_t d = 0; d < hd; ++d) {
      const F qd = load<W>(qt + d * W);
      for (int g = 0; g < kKeys; ++g) acc[g] = fmadd(qd, splat(kj[g * ldk + d]), acc[g]);
    }
    for (int g = 0; g < kKeys; ++g) {
      store<W>(tile + (j + g) * W, acc[g]);
      mx = acc[g] > mx ? acc[g] : mx;
    }
  }
  for (; j < s; ++j) {
    F acc = {};
    const float* kj = k + j * ldk;
    for (int64_t d = 0; d < hd; ++d) acc = fmadd(load<W>(qt + d * W), splat(kj[d]), acc);
    store<W>(tile + j * W, acc);
    mx = acc > mx ? acc : mx;
  }
  return mx;
}

// e in place of the scores; returns 1 / sum per lane.
template <int W>
inline typename Vec<W>::F fused_exp_sum(float* tile, int64_t s, typename Vec<W>::F mx) {
  using F = typename Vec<W>::F;
  F lane[16] = {};
  int64_t j = 0;
  for (; j + 16 <= s; j += 16)
    for (int m = 0; m < 16; ++m) {
      float* p = tile + (j + m) * W;
      const F e = exp_nonpositive_fma_v<W>(load<W>(p) - mx);
      store<W>(p, e);
      lane[m] += e;
    }
  for (int m = 0; j < s; ++j, ++m) {
    float* p = tile + j * W;
    const F e = exp_nonpositive_fma_v<W>(load<W>(p) - mx);
    store<W>(p, e);
    lane[m] += e;
  }
  for (int i = 0; i < 8; ++i) lane[i] += lane[i + 8];
  for (int i = 0; i < 4; ++i) lane[i] += lane[i + 4];
  for (int i = 0; i < 2; ++i) lane[i] += lane[i + 2];
  return splat(1.0f) / (lane[0] + lane[1]);
}

// Output columns [i0, i0 + N) of the tile into ot[i * W + l].
template <int W, int N>
inline void fused_values(const float* tile, const float* v, int64_t ldv, int64_t s, int64_t i0,
                         typename Vec<W>::F inv, float* ot) {
  using F = typename Vec<W>::F;
  F c[N] = {};
  for (int64_t j0 = 0; j0 < s; j0 += 256) {
    const int64_t j1 = std::min(s, j0 + 256);
    F acc[N] = {};
    for (int64_t j = j0; j < j1; ++j) {
      const F e = load<W>(tile + j * W);
      const float* vj = v + j * ldv + i0;
      for (int i = 0; i < N; ++i) acc[i] = fmadd(e, splat(vj[i]), acc[i]);
    }
    for (int i = 0; i < N; ++i) c[i] = c[i] + acc[i];
  }
  for (int i = 0; i < N; ++i) store<W>(ot + (i0 + i) * W, c[i] * inv);
}

// fused_values<W, n> for a run-time n in [1, N]: the column count is a
// template argument so the accumulators stay in registers and no value
// beyond the head's columns is read.
template <int W, int N>
inline void fused_values_n(int64_t n, const float* tile, const float* v, int64_t ldv, int64_t s, int64_t i0,
                           typename Vec<W>::F inv, float* ot) {
  if constexpr (N > 1) {
    if (n < N) {
      fused_values_n<W, N - 1>(n, tile, v, ldv, s, i0, inv, ot);
      return;
    }
  }
  fused_values<W, N>(tile, v, ldv, s, i0, inv, ot);
}

// kKeys: keys whose score chains interleave; kCols: output columns per
// sweep over the keys (the accumulators one sweep keeps in registers).
template <int W, int kKeys, int kCols>
void fused_attention_vector(const i2a::kernels::FusedAttentionArgs& a, int64_t row_begin, int64_t row_end,
                            float* scratch) {
  const int64_t s = a.keys, hd = a.head_dim;
  float* tile = scratch;         // s x W: scores, then exponentials
  float* qt = tile + s * W;      // 16 x W: the tile's queries, transposed
  float* ot = qt + 16 * W;       // 16 x W: its outputs, transposed
  for (int64_t r0 = row_begin; r0 < row_end; r0 += W) {
    const int64_t nr = std::min<int64_t>(W, row_end - r0);
    for (int64_t d = 0; d < hd; ++d)
      for (int64_t l = 0; l < W; ++l) qt[d * W + l] = l < nr ? a.q[(r0 + l) * a.ldq + d] : 0.0f;
    const auto mx = fused_scores<W, kKeys>(qt, a.k, a.ldk, s, hd, tile);
    const auto inv = fused_exp_sum<W>(tile, s, mx);
    for (int64_t i0 = 0; i0 < hd; i0 += kCols)
      fused_values_n<W, kCols>(std::min<int64_t>(kCols, hd - i0), tile, a.v, a.ldv, s, i0, inv, ot);
    for (int64_t l = 0; l < nr; ++l) {
      float* out = a.out + (r0 + l) * a.ldo;
      for (int64_t i = 0; i < hd; ++i) out[i] = ot[i * W + l];
    }
  }
}

}  // namespace
