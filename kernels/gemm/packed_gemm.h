// Packed GEMM: C[m, n] = act(sum_k A[m, k] * B[k, n] + bias_n[n]) with B
// packed once (at prepare, into the arena) into the layout the register-tile
// micro-kernel reads: column panels of NR, each K x NR row-major, the last
// panel zero-padded (pack_b_*). A is row-major (M x K, stride lda), C
// row-major (stride ldc).
//
// Arithmetic contract: the fma_k256 order of gemm.h, bit for bit on every
// ISA: c = bias (or 0); for each block of 256 k: acc = 0, acc = fma(a, b,
// acc) in k order; c = c + acc; then ReLU (v < 0 ? 0 : v, so NaN and -0.0
// pass). A register tile holds each output element's accumulator in one
// vector lane and walks k in order, so vectorising changes no bit.
//
// Only [m_begin, m_end) x [n_begin, n_end) of C is written; n_begin must be
// a multiple of the kernel's NR (panels start there). Any split of the output
// gives the same bits (the threads' contract).
#pragma once

#include <cstdint>

#include "kernels/gemm/gemm.h"

namespace i2a::kernels {

struct PackedGemmArgs {
  int64_t M = 0, N = 0, K = 0;
  const float* a = nullptr;
  int64_t lda = 0;
  const float* bp = nullptr;  // pack_b_* output for this kernel's NR
  float* c = nullptr;
  int64_t ldc = 0;
  const float* bias_n = nullptr;  // N, optional
  bool relu = false;
};

using PackedGemmFn = void (*)(const PackedGemmArgs& args, const GemmRange& range);

// A packed GEMM variant, the panel width its packing must use and its
// register tile's rows (callers split rows at multiples of mr, so that no
// part ends in a partial row tile; any split gives the same bits).
struct PackedGemm {
  PackedGemmFn fn = nullptr;
  int64_t nr = 0;
  int64_t mr = 1;
};

// Floats of a packed K x N operand for panel width nr.
inline int64_t packed_b_floats(int64_t K, int64_t N, int64_t nr) { return (N + nr - 1) / nr * nr * K; }
// B[k][n] = src[n * ld + k]: a Linear weight (out x in, row-major) or the
// keys of an attention head (rows = keys).
void pack_b_from_rows(const float* src, int64_t ld, int64_t N, int64_t K, int64_t nr, float* dst);
// B[k][n] = src[k * ld + n]: a plain row-major K x N matrix (the values of
// an attention head).
void pack_b_from_cols(const float* src, int64_t ld, int64_t K, int64_t N, int64_t nr, float* dst);

// Variants: gemm_f32_fma_k256_packed_<MR>x<NR>_<isa>; see kernel_list.h.
void gemm_f32_fma_k256_packed_4x16_scalar(const PackedGemmArgs& args, const GemmRange& range);
void gemm_f32_fma_k256_packed_4x8_scalar(const PackedGemmArgs& args, const GemmRange& range);
void gemm_f32_fma_k256_packed_6x16_avx2(const PackedGemmArgs& args, const GemmRange& range);
void gemm_f32_fma_k256_packed_12x8_avx2(const PackedGemmArgs& args, const GemmRange& range);
void gemm_f32_fma_k256_packed_12x32_avx512(const PackedGemmArgs& args, const GemmRange& range);
void gemm_f32_fma_k256_packed_16x16_avx512(const PackedGemmArgs& args, const GemmRange& range);
void gemm_f32_fma_k256_packed_6x16_neon(const PackedGemmArgs& args, const GemmRange& range);
void gemm_f32_fma_k256_packed_12x8_neon(const PackedGemmArgs& args, const GemmRange& range);

}  // namespace i2a::kernels
