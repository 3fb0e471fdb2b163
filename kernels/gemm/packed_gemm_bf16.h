// Packed GEMM with bf16 operands and float32 accumulation, the opt-in
// `--precision bf16` mode of the denoising head's Linear layers (never the
// default; docs/kernels.md §2, docs/runtime.md §10):
//   C[m, n] = act(sum_k bf16(A[m, k]) * Bbf16[k, n] + bias_n[n])
// B is packed once (at prepare) from float32 into bf16 column panels of NR;
// A stays float32 in memory and is converted at the tile.
//
// Conversion (bf16_from_f32): round to nearest even on the upper 16 bits;
// a denormal input becomes a zero of its sign and a NaN stays a quiet NaN
// (what VCVTNE2PS2BF16 does, whatever MXCSR says).
//
// Arithmetic contract ("dp2_k256"), per output element:
//   c = bias (or 0); per block of 256 k (128 pairs): acc = 0; for each pair
//   p = (2q, 2q+1) in order: acc = round(round(acc + a1*b1) + a0*b0), where
//   a1*b1 is the odd (k = 2q+1) product and a0*b0 the even one, both exact in
//   float32 (8-bit significands), denormal sums flushed to zero; c = c + acc;
//   then ReLU (v < 0 ? 0 : v). An odd K is padded with a zero pair element.
// This is VDPBF16PS's documented per-lane order (Intel SDM: the odd pair
// first); kernels_test checks that the AVX512-BF16 kernel gives the scalar
// reference's bits. The two operand roundings cost ~3 significant decimal
// digits: |C - C_fp32| <= ~2 * 2^-8 * sum_k |A B| (tested).
//
// Packed layout: panel p (columns p*NR ..) holds Kp = K rounded up to even
// rows; pair q of column j sits at panel[(q * NR + j) * 2 + {0: k = 2q, 1: k = 2q+1}]
// (one 32-bit word per column and pair, as VDPBF16PS reads it); the last
// panel's missing columns and the padded k are zero.
//
// Only [m_begin, m_end) x [n_begin, n_end) of C is written; n_begin a
// multiple of NR. Any split gives the same bits.
#pragma once

#include <cstdint>

#include "kernels/gemm/gemm.h"

namespace i2a::kernels {

struct PackedGemmBf16Args {
  int64_t M = 0, N = 0, K = 0;
  const float* a = nullptr;
  int64_t lda = 0;
  const uint16_t* bp = nullptr;  // pack_b_bf16_* output for this kernel's NR
  float* c = nullptr;
  int64_t ldc = 0;
  const float* bias_n = nullptr;  // N, optional
  bool relu = false;
};

using PackedGemmBf16Fn = void (*)(const PackedGemmBf16Args& args, const GemmRange& range);

// A bf16 packed GEMM variant and its panel width; fn == nullptr when the
// CPU (or the forced ISA) has no such kernel: the mode is then refused.
struct PackedGemmBf16 {
  PackedGemmBf16Fn fn = nullptr;
  int64_t nr = 0;
  int64_t mr = 1;  // register tile rows (the split rule of PackedGemm)
};

uint16_t bf16_from_f32(float v);
float f32_from_bf16(uint16_t v);

// bf16 elements of a packed K x N operand for panel width nr.
inline int64_t packed_b_bf16_elements(int64_t K, int64_t N, int64_t nr) {
  return (N + nr - 1) / nr * nr * ((K + 1) / 2 * 2);
}
// B[k][n] = src[n * ld + k] (a Linear weight, out x in).
void pack_b_bf16_from_rows(const float* src, int64_t ld, int64_t N, int64_t K, int64_t nr, uint16_t* dst);
// B[k][n] = src[k * ld + n] (a row-major K x N matrix, e.g. one float32
// packed panel of packed_gemm.h with ld = its NR).
void pack_b_bf16_from_cols(const float* src, int64_t ld, int64_t K, int64_t N, int64_t nr, uint16_t* dst);

// Variants: gemm_bf16_dp2_k256_packed_<MR>x<NR>_<isa>; kernel_list.h.
void gemm_bf16_dp2_k256_packed_1x32_scalar(const PackedGemmBf16Args& args, const GemmRange& range);
#if defined(__x86_64__)
void gemm_bf16_dp2_k256_packed_12x32_avx512bf16(const PackedGemmBf16Args& args, const GemmRange& range);
// AMX-BF16 tiles (packed_gemm_bf16_amx.cpp): the same layout and block
// structure, within a stated bound of the reference (not bit-equal).
void gemm_bf16_amx_k256_packed_32x32_amx(const PackedGemmBf16Args& args, const GemmRange& range);
// Asks Linux once for the AMX tile state; false where it is refused.
bool amx_bf16_permitted();
#endif

}  // namespace i2a::kernels
