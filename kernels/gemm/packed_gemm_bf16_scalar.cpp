// The bf16 packed GEMM's scalar reference (contract in packed_gemm_bf16.h),
// the conversions and the packers. Portable: built on every architecture.
#include <algorithm>
#include <cstring>

#include "kernels/gemm/packed_gemm_bf16.h"

namespace i2a::kernels {
namespace {

uint32_t bits_of(float v) {
  uint32_t u = 0;
  std::memcpy(&u, &v, 4);
  return u;
}
float float_of(uint32_t u) {
  float v = 0;
  std::memcpy(&v, &u, 4);
  return v;
}

// Denormal results become zeros of their sign (VDPBF16PS ignores MXCSR and
// flushes).
float flush(float v) { return (bits_of(v) & 0x7f800000u) == 0 ? float_of(bits_of(v) & 0x80000000u) : v; }

}  // namespace

uint16_t bf16_from_f32(float v) {
  const uint32_t u = bits_of(v);
  if ((u & 0x7f800000u) == 0) return static_cast<uint16_t>((u >> 16) & 0x8000u);  // zero, denormal -> signed zero
  if ((u & 0x7fffffffu) > 0x7f800000u) return static_cast<uint16_t>((u >> 16) | 0x0040u);  // quiet NaN
  const uint32_t rounded = u + 0x7fffu + ((u >> 16) & 1u);  // nearest, ties to even (overflow -> inf)
  return static_cast<uint16_t>(rounded >> 16);
}

float f32_from_bf16(uint16_t v) { return float_of(static_cast<uint32_t>(v) << 16); }

namespace {

// Element (k, n) of B at src[n * n_stride + k * k_stride]: one loop for both
// source layouts.
void pack_b_bf16_strided(const float* src, int64_t n_stride, int64_t k_stride, int64_t N, int64_t K, int64_t nr,
                         uint16_t* dst) {
  const int64_t kp = (K + 1) / 2 * 2;
  for (int64_t n0 = 0; n0 < N; n0 += nr) {
    const int64_t nv = std::min(nr, N - n0);
    uint16_t* panel = dst + n0 * kp;
    for (int64_t k = 0; k < kp; ++k)
      for (int64_t j = 0; j < nr; ++j)
        panel[((k / 2) * nr + j) * 2 + (k & 1)] =
            k < K && j < nv ? bf16_from_f32(src[(n0 + j) * n_stride + k * k_stride]) : 0;
  }
}

}  // namespace

void pack_b_bf16_from_rows(const float* src, int64_t ld, int64_t N, int64_t K, int64_t nr, uint16_t* dst) {
  pack_b_bf16_strided(src, ld, 1, N, K, nr, dst);
}

void pack_b_bf16_from_cols(const float* src, int64_t ld, int64_t K, int64_t N, int64_t nr, uint16_t* dst) {
  pack_b_bf16_strided(src, 1, ld, N, K, nr, dst);
}

// One output element at a time, straight from the contract.
void gemm_bf16_dp2_k256_packed_1x32_scalar(const PackedGemmBf16Args& g, const GemmRange& r) {
  constexpr int64_t kNR = 32, kPairsPerBlock = 128;
  const int64_t m_end = std::min(r.m_end, g.M), n_end = std::min(r.n_end, g.N);
  const int64_t kp = (g.K + 1) / 2 * 2, pairs = kp / 2;
  for (int64_t m = r.m_begin; m < m_end; ++m) {
    const float* a = g.a + m * g.lda;
    for (int64_t n = r.n_begin; n < n_end; ++n) {
      const uint16_t* panel = g.bp + (n / kNR) * kNR * kp;
      const int64_t j = n % kNR;
      float c = g.bias_n != nullptr ? g.bias_n[n] : 0.0f;
      for (int64_t q0 = 0; q0 < pairs; q0 += kPairsPerBlock) {
        float acc = 0.0f;
        for (int64_t q = q0; q < std::min(pairs, q0 + kPairsPerBlock); ++q) {
          const float a0 = f32_from_bf16(bf16_from_f32(a[2 * q]));
          const float a1 = 2 * q + 1 < g.K ? f32_from_bf16(bf16_from_f32(a[2 * q + 1])) : 0.0f;
          const float b0 = f32_from_bf16(panel[(q * kNR + j) * 2]);
          const float b1 = f32_from_bf16(panel[(q * kNR + j) * 2 + 1]);
          acc = flush(acc + a1 * b1);
          acc = flush(acc + a0 * b0);
        }
        c = c + acc;
      }
      g.c[m * g.ldc + n] = (g.relu && c < 0.0f) ? 0.0f : c;
    }
  }
}

}  // namespace i2a::kernels
