// GEMM: C[m, n] = act(sum_k A[m, k] * B[k, n] + bias), all row-major float32.
//
// A is M x K (row stride lda), B is K x N (row stride ldb), C is M x N (row
// stride ldc). For a Linear layer B is the transposed weight W^T, packed once
// at prepare time; for a convolution A is the weight (Co x Ci*kh*kw) and B the
// im2col matrix. bias_n (length N, per column) and bias_m (length M, per row)
// are optional (nullptr); at most one is used.
//
// Arithmetic contract (what other variants must reproduce to the tolerance
// of tests/kernels): each element is acc = 0; for k = 0..K-1: acc += a * b
// (product rounded, then sum rounded: no FMA), then acc + bias, then ReLU.
// The *_acc64 variant accumulates in double and rounds once at the end.
// The *_fma_k256 variant reproduces the accumulation order of the BLAS the
// reference PyTorch build calls for Linear/bmm/1x1 conv (OpenBLAS sgemm):
// c = bias (or 0); for each block of 256 k: acc = 0, acc = fma(a, b, acc)
// in k order; c = c + acc; then ReLU. It makes the encoder's features (and
// with them farthest point sampling) agree with the reference bit for bit
// wherever the inputs do.
// Only the block [m_begin, m_end) x [n_begin, n_end) of C is written.
#pragma once

#include <cstdint>

namespace i2a::kernels {

struct GemmArgs {
  int64_t M = 0, N = 0, K = 0;
  const float* a = nullptr;
  int64_t lda = 0;
  const float* b = nullptr;
  int64_t ldb = 0;
  float* c = nullptr;
  int64_t ldc = 0;
  const float* bias_n = nullptr;
  const float* bias_m = nullptr;
  bool relu = false;
};

struct GemmRange {
  int64_t m_begin = 0, m_end = 0, n_begin = 0, n_end = 0;
};

using GemmFn = void (*)(const GemmArgs& args, const GemmRange& range);

void gemm_f32_scalar(const GemmArgs& args, const GemmRange& range);
void gemm_f32_acc64_scalar(const GemmArgs& args, const GemmRange& range);
void gemm_f32_fma_k256_scalar(const GemmArgs& args, const GemmRange& range);
void gemm_f32_fma_k256_fma3(const GemmArgs& args, const GemmRange& range);  // needs CPU FMA

}  // namespace i2a::kernels
