// Vector packing of the implicit-GEMM convolution's column panels: the same
// floats as pack_conv_panel (conv_gemm.h), built with masked vector loads
// instead of per-run copies. Included by an ISA's file inside an anonymous
// namespace (its flags only), with a lane type V providing
//   static constexpr int kLanes;  using Vec;
//   static Vec zero();
//   static Vec load_or(Vec acc, const float* p, uint32_t lanes);  // acc | p[l] where bit l is set, no
//                                                                 // access to the other lanes' addresses
//   static void store(float* p, Vec v);
// Lane j of a panel row (pixel p0 + j, tap (ci, dy, dx)) reads input column
// colbase(run) + dx + j of row oy(run) + dy - pad, where a run is the panel's
// pixels inside one output row; a lane mask per run and dx keeps the lanes of
// that run whose column is inside the image, so the padding's zeros come from
// the zeroed accumulator. Stride 1 and kernels up to 8 (every convolution of
// the backbone but the stem's first, which is 0.2 % of its FLOPs); others
// use the scalar packer.
#include <algorithm>
#include <cstdint>

namespace {

constexpr int kVecPackMaxKernel = 8;
constexpr int64_t kVecPackMaxNr = 64;

// Bits [lo, hi) of a 64-lane mask, clipped to [0, 64).
inline uint64_t lane_range(int64_t lo, int64_t hi) {
  lo = std::max<int64_t>(lo, 0);
  hi = std::min<int64_t>(hi, 64);
  if (hi <= lo) return 0;
  const uint64_t upto_hi = hi == 64 ? ~uint64_t{0} : (uint64_t{1} << hi) - 1;
  return upto_hi & ~((uint64_t{1} << lo) - 1);
}

template <class V>
void pack_conv_panel_vector(const i2a::kernels::ConvGemmArgs& g, int64_t k0, int64_t kc, int64_t p0, int64_t nv,
                            int64_t nr, float* dst) {
  const i2a::kernels::ConvGeometry& geo = g.geo;
  if (geo.stride != 1 || geo.kernel > kVecPackMaxKernel || nr > kVecPackMaxNr || nr % V::kLanes != 0) {
    i2a::kernels::pack_conv_panel(g, k0, kc, p0, nv, nr, dst);
    return;
  }
  const int64_t wo = geo.out_width();
  const int64_t kk = geo.kernel * geo.kernel;
  int64_t run_oy[kVecPackMaxNr];
  int64_t run_col[kVecPackMaxNr];  // input column of lane 0 at dx = 0
  uint64_t run_mask[kVecPackMaxNr][kVecPackMaxKernel];
  int nruns = 0;
  for (int64_t j = 0; j < nv;) {
    const int64_t p = p0 + j;
    const int64_t oy = p / wo, ox = p % wo;
    const int64_t len = std::min(nv - j, wo - ox);
    run_oy[nruns] = oy;
    run_col[nruns] = ox - geo.pad - j;
    for (int64_t dx = 0; dx < geo.kernel; ++dx) {
      // Lanes of the run whose column col + dx + lane is in [0, width).
      const int64_t col = run_col[nruns] + dx;
      run_mask[nruns][dx] = lane_range(j, j + len) & lane_range(-col, geo.width - col);
    }
    ++nruns;
    j += len;
  }
  constexpr int L = V::kLanes;
  constexpr uint64_t kChunk = (uint64_t{1} << L) - 1;
  int64_t ci = k0 / kk, dy = (k0 % kk) / geo.kernel, dx = k0 % geo.kernel;
  for (int64_t kidx = k0; kidx < k0 + kc; ++kidx) {
    const float* plane = g.x + ci * geo.height * geo.width;
    float* out = dst + (kidx - k0) * nr;
    for (int64_t h = 0; h < nr; h += L) {
      typename V::Vec acc = V::zero();
      for (int r = 0; r < nruns; ++r) {
        const int64_t iy = run_oy[r] - geo.pad + dy;
        const auto lanes = static_cast<uint32_t>((run_mask[r][dx] >> h) & kChunk);
        if (iy < 0 || iy >= geo.height || lanes == 0) continue;
        // Only the masked lanes' addresses are inside the image; the
        // others are never accessed (masked loads suppress them).
        const intptr_t offset = static_cast<intptr_t>(iy * geo.width + run_col[r] + dx + h);
        acc = V::load_or(acc, reinterpret_cast<const float*>(reinterpret_cast<intptr_t>(plane) +
                                                             offset * static_cast<intptr_t>(sizeof(float))),
                         lanes);
      }
      V::store(out + h, acc);
    }
    if (++dx == geo.kernel) {
      dx = 0;
      if (++dy == geo.kernel) {
        dy = 0;
        ++ci;
      }
    }
  }
}

}  // namespace
