// Fused attention of one head (the denoising head's self-attention): scores,
// unnormalised softmax and values in one pass over a tile of query rows,
// with head_dim <= 16 (the policy's is 15):
//   s_rj  = q_r . k_j                    one FMA chain from +0 in d order
//   e_rj  = exp_nonpositive_fma(s_rj - max_j s_rj)
//   inv_r = 1 / (the 16-lane float sum of e_rj, lane j % 16, fixed tree)
//   out_ri = float(fma_k256 over j of e_rj * v_ji) * inv_r
// That is, per element, exactly what the unfused path computes (packed GEMM
// q k^T, softmax_exp.h, packed GEMM P v, 1/sum applied to the 15 outputs),
// so every variant gives the same bits as the unfused path and as each
// other on every ISA, for finite inputs (the engine validates them).
//
// Why fused: with head dim 15 the unfused path wrote a 411 x 411 score
// matrix per head (675 KB, beyond L2 on small cores), packed each head's
// keys and values, ran a K = 15 GEMM whose epilogue (one store per 15
// FMAs) dominated, and read the scores twice more. Here the vector lanes
// are W query rows: q^T of the tile sits in L1, keys and values are read in
// place (row-major, any stride; one broadcast per FMA, no packing), the row
// maximum and the 16 sum lanes are plain vertical vector operations, and
// the keys x W tile of scores / exponentials stays in L1 (411 keys: 26 KB
// at W = 16) or L2 (2048 keys: 128 KB). Two passes over the scores (the
// maximum must be known before the first exponential): no online softmax,
// whose rescaling would change the bits.
//
// Rows [row_begin, row_end) of the output are written, nothing else (any
// split of the rows gives the same bits: the threads' contract).
#pragma once

#include <cstdint>

namespace i2a::kernels {

constexpr int64_t kFusedAttentionMaxHeadDim = 16;

struct FusedAttentionArgs {
  int64_t rows = 0;      // query rows
  int64_t keys = 0;      // >= 1
  int64_t head_dim = 0;  // 1 .. kFusedAttentionMaxHeadDim
  const float* q = nullptr;  // rows x head_dim, row stride ldq (scaled, rotary applied)
  int64_t ldq = 0;
  const float* k = nullptr;  // keys x head_dim, row stride ldk (rotary applied)
  int64_t ldk = 0;
  const float* v = nullptr;  // keys x head_dim, row stride ldv
  int64_t ldv = 0;
  float* out = nullptr;  // rows x head_dim, row stride ldo
  int64_t ldo = 0;
};

// scratch: fused_attention_scratch_floats(keys) floats, owned by the caller
// (one per thread), any alignment.
using FusedAttentionFn = void (*)(const FusedAttentionArgs& args, int64_t row_begin, int64_t row_end,
                                  float* scratch);

// A variant and its row tile (the vector width in floats; 1 for scalar).
struct FusedAttention {
  FusedAttentionFn fn = nullptr;
  int64_t rows = 0;
};

// Enough for every variant: keys x 16 scores, q^T and the outputs (16 x 16 each).
inline int64_t fused_attention_scratch_floats(int64_t keys) { return (keys + 32) * 16; }

// Variants: attention_f32_fused_softmax_exp_<rows>_<isa> (kernel_list.h).
// The scalar one is the reference, one query row at a time.
void attention_f32_fused_softmax_exp_1row_scalar(const FusedAttentionArgs& args, int64_t row_begin,
                                                 int64_t row_end, float* scratch);
void attention_f32_fused_softmax_exp_8rows_avx2(const FusedAttentionArgs& args, int64_t row_begin,
                                                int64_t row_end, float* scratch);
void attention_f32_fused_softmax_exp_16rows_avx512(const FusedAttentionArgs& args, int64_t row_begin,
                                                   int64_t row_end, float* scratch);
void attention_f32_fused_softmax_exp_4rows_neon(const FusedAttentionArgs& args, int64_t row_begin,
                                                int64_t row_end, float* scratch);

}  // namespace i2a::kernels
