// Column panels of the implicit-GEMM convolution (conv_gemm.h): per k row
// the panel's pixels are split into runs inside one output row, each a
// contiguous (stride 1) or strided copy of one input row with zeros where
// the taps fall into the padding.
#include <algorithm>
#include <cstring>

#include "kernels/conv2d/conv_gemm.h"

namespace i2a::kernels {
namespace {

struct Run {
  int64_t j0, len, oy, ox0;
};

}  // namespace

void pack_conv_panel(const ConvGemmArgs& g, int64_t k0, int64_t kc, int64_t p0, int64_t nv, int64_t nr, float* dst) {
  const ConvGeometry& geo = g.geo;
  const int64_t wo = geo.out_width();
  const int64_t kk = geo.kernel * geo.kernel;
  const int64_t s = geo.stride;
  Run runs[64];
  int nruns = 0;
  for (int64_t j = 0; j < nv && nruns < 64;) {
    const int64_t p = p0 + j;
    const int64_t oy = p / wo, ox = p % wo;
    const int64_t len = std::min(nv - j, wo - ox);
    runs[nruns++] = Run{j, len, oy, ox};
    j += len;
  }
  // (ci, dy, dx) of k0, then stepped (no divisions per k row).
  int64_t ci = k0 / kk, dy = (k0 % kk) / geo.kernel, dx = k0 % geo.kernel;
  for (int64_t kidx = k0; kidx < k0 + kc; ++kidx) {
    const float* plane = g.x + ci * geo.height * geo.width;
    float* out = dst + (kidx - k0) * nr;
    for (int r = 0; r < nruns; ++r) {
      const Run& run = runs[r];
      float* o = out + run.j0;
      const int64_t iy = run.oy * s - geo.pad + dy;
      if (iy < 0 || iy >= geo.height) {
        std::memset(o, 0, static_cast<size_t>(run.len) * sizeof(float));
        continue;
      }
      const float* src = plane + iy * geo.width;
      const int64_t ix0 = run.ox0 * s - geo.pad + dx;  // input column of t = 0
      // Valid t: 0 <= ix0 + t * s < width.
      int64_t t_lo = 0;
      while (t_lo < run.len && ix0 + t_lo * s < 0) ++t_lo;
      int64_t t_hi = run.len;
      while (t_hi > t_lo && ix0 + (t_hi - 1) * s >= geo.width) --t_hi;
      for (int64_t t = 0; t < t_lo; ++t) o[t] = 0.0f;
      if (s == 1) {
        if (t_hi > t_lo) std::memcpy(o + t_lo, src + ix0 + t_lo, static_cast<size_t>(t_hi - t_lo) * sizeof(float));
      } else {
        for (int64_t t = t_lo; t < t_hi; ++t) o[t] = src[ix0 + t * s];
      }
      for (int64_t t = t_hi; t < run.len; ++t) o[t] = 0.0f;
    }
    for (int64_t j = nv; j < nr; ++j) out[j] = 0.0f;
    if (++dx == geo.kernel) {
      dx = 0;
      if (++dy == geo.kernel) {
        dy = 0;
        ++ci;
      }
    }
  }
}

}  // namespace i2a::kernels
