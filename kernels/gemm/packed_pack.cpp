// Packing into the micro-kernels' panel layout (packed_gemm.h): portable,
// run at prepare for weights and once per head for attention keys/values.
#include <algorithm>

#include "kernels/gemm/packed_gemm.h"

namespace i2a::kernels {

void pack_b_from_rows(const float* src, int64_t ld, int64_t N, int64_t K, int64_t nr, float* dst) {
  for (int64_t n0 = 0; n0 < N; n0 += nr) {
    const int64_t nv = std::min(nr, N - n0);
    float* panel = dst + n0 * K;  // n0 / nr panels of K x nr before this one
    for (int64_t k = 0; k < K; ++k) {
      float* row = panel + k * nr;
      for (int64_t j = 0; j < nv; ++j) row[j] = src[(n0 + j) * ld + k];
      for (int64_t j = nv; j < nr; ++j) row[j] = 0.0f;
    }
  }
}

void pack_b_from_cols(const float* src, int64_t ld, int64_t K, int64_t N, int64_t nr, float* dst) {
  for (int64_t n0 = 0; n0 < N; n0 += nr) {
    const int64_t nv = std::min(nr, N - n0);
    float* panel = dst + n0 * K;
    for (int64_t k = 0; k < K; ++k) {
      float* row = panel + k * nr;
      const float* s = src + k * ld + n0;
      for (int64_t j = 0; j < nv; ++j) row[j] = s[j];
      for (int64_t j = nv; j < nr; ++j) row[j] = 0.0f;
    }
  }
}

}  // namespace i2a::kernels
