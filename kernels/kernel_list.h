// Every kernel variant, one X-macro list per family, included by the kernel
// tests and benchmarks so that no variant exists untested or unmeasured.
// I2A_KERNEL(family, function, isa); packed GEMMs also give (MR, NR).
#pragma once

#if defined(__x86_64__)
// Same bits as gemm_f32_fma_k256_scalar; only runs on CPUs with FMA.
#define I2A_GEMM_FMA3_KERNELS(X) X(gemm_fma_k256, gemm_f32_fma_k256_fma3, ::i2a::kernels::Isa::kScalar)
#else
#define I2A_GEMM_FMA3_KERNELS(X)
#endif

#define I2A_GEMM_KERNELS(X)                                            \
  X(gemm, gemm_f32_scalar, ::i2a::kernels::Isa::kScalar)               \
  X(gemm_acc64, gemm_f32_acc64_scalar, ::i2a::kernels::Isa::kScalar)   \
  X(gemm_fma_k256, gemm_f32_fma_k256_scalar, ::i2a::kernels::Isa::kScalar) \
  I2A_GEMM_FMA3_KERNELS(X)

#define I2A_IM2COL_KERNELS(X) X(im2col, im2col_scalar, ::i2a::kernels::Isa::kScalar)
#define I2A_AVGPOOL_KERNELS(X) X(avgpool, avgpool_scalar, ::i2a::kernels::Isa::kScalar)
#define I2A_LAYERNORM_KERNELS(X) X(layernorm, layernorm_scalar, ::i2a::kernels::Isa::kScalar)
#if defined(__x86_64__)
#define I2A_SOFTMAX_ISA_KERNELS(X)                                   \
  X(softmax, softmax_rows_avx2, ::i2a::kernels::Isa::kAvx2)          \
  X(softmax, softmax_rows_avx512, ::i2a::kernels::Isa::kAvx512)
#elif defined(__aarch64__)
#define I2A_SOFTMAX_ISA_KERNELS(X) X(softmax, softmax_rows_neon, ::i2a::kernels::Isa::kNeon)
#else
#define I2A_SOFTMAX_ISA_KERNELS(X)
#endif
#define I2A_SOFTMAX_KERNELS(X) X(softmax, softmax_rows_scalar, ::i2a::kernels::Isa::kScalar) I2A_SOFTMAX_ISA_KERNELS(X)
#if defined(__x86_64__)
#define I2A_SOFTMAX_EXP_ISA_KERNELS(X)                                                  \
  X(softmax_exp, softmax_exp_f32_fma_lanes16_avx2, ::i2a::kernels::Isa::kAvx2)          \
  X(softmax_exp, softmax_exp_f32_fma_lanes16_avx512, ::i2a::kernels::Isa::kAvx512)
#elif defined(__aarch64__)
#define I2A_SOFTMAX_EXP_ISA_KERNELS(X) X(softmax_exp, softmax_exp_f32_fma_lanes16_neon, ::i2a::kernels::Isa::kNeon)
#else
#define I2A_SOFTMAX_EXP_ISA_KERNELS(X)
#endif
#define I2A_SOFTMAX_EXP_KERNELS(X) \
  X(softmax_exp, softmax_exp_f32_fma_lanes16_scalar, ::i2a::kernels::Isa::kScalar) I2A_SOFTMAX_EXP_ISA_KERNELS(X)
// Fused attention of one head (attention/fused_attention.h), the same bits
// as the scalar reference: X(family, function, isa, rows per tile).
#if defined(__x86_64__)
#define I2A_FUSED_ATTENTION_ISA_KERNELS(X)                                                          \
  X(attention_fused, attention_f32_fused_softmax_exp_8rows_avx2, ::i2a::kernels::Isa::kAvx2, 8)     \
  X(attention_fused, attention_f32_fused_softmax_exp_16rows_avx512, ::i2a::kernels::Isa::kAvx512, 16)
#elif defined(__aarch64__)
#define I2A_FUSED_ATTENTION_ISA_KERNELS(X) \
  X(attention_fused, attention_f32_fused_softmax_exp_4rows_neon, ::i2a::kernels::Isa::kNeon, 4)
#else
#define I2A_FUSED_ATTENTION_ISA_KERNELS(X)
#endif
#define I2A_FUSED_ATTENTION_KERNELS(X)                                                          \
  X(attention_fused, attention_f32_fused_softmax_exp_1row_scalar, ::i2a::kernels::Isa::kScalar, 1) \
  I2A_FUSED_ATTENTION_ISA_KERNELS(X)
#define I2A_ROTARY_KERNELS(X) X(rotary, rotary_apply_scalar, ::i2a::kernels::Isa::kScalar)
#define I2A_BILINEAR_KERNELS(X) X(bilinear, bilinear_resize_scalar, ::i2a::kernels::Isa::kScalar)

// Packed GEMMs (kernels/gemm/packed_gemm.h), all of the fma_k256 contract:
// X(family, function, isa, MR, NR). Only the ISA's own variants are built.
#define I2A_PACKED_GEMM_PORTABLE_KERNELS(X)                                                 \
  X(gemm_packed, gemm_f32_fma_k256_packed_4x16_scalar, ::i2a::kernels::Isa::kScalar, 4, 16) \
  X(gemm_packed, gemm_f32_fma_k256_packed_4x8_scalar, ::i2a::kernels::Isa::kScalar, 4, 8)
#if defined(__x86_64__)
#define I2A_PACKED_GEMM_ISA_KERNELS(X)                                                          \
  X(gemm_packed, gemm_f32_fma_k256_packed_6x16_avx2, ::i2a::kernels::Isa::kAvx2, 6, 16)         \
  X(gemm_packed, gemm_f32_fma_k256_packed_12x8_avx2, ::i2a::kernels::Isa::kAvx2, 12, 8)         \
  X(gemm_packed, gemm_f32_fma_k256_packed_12x32_avx512, ::i2a::kernels::Isa::kAvx512, 12, 32)   \
  X(gemm_packed, gemm_f32_fma_k256_packed_16x16_avx512, ::i2a::kernels::Isa::kAvx512, 16, 16)
#elif defined(__aarch64__)
#define I2A_PACKED_GEMM_ISA_KERNELS(X)                                                  \
  X(gemm_packed, gemm_f32_fma_k256_packed_6x16_neon, ::i2a::kernels::Isa::kNeon, 6, 16) \
  X(gemm_packed, gemm_f32_fma_k256_packed_12x8_neon, ::i2a::kernels::Isa::kNeon, 12, 8)
#else
#define I2A_PACKED_GEMM_ISA_KERNELS(X)
#endif
#define I2A_PACKED_GEMM_KERNELS(X) I2A_PACKED_GEMM_PORTABLE_KERNELS(X) I2A_PACKED_GEMM_ISA_KERNELS(X)

// Implicit-GEMM convolutions (kernels/conv2d/conv_gemm.h, fma_k256 contract
// with a per-row bias): X(family, function, isa, MR, NR).
#define I2A_CONV_GEMM_PORTABLE_KERNELS(X) \
  X(conv_implicit, conv2d_f32_fma_k256_implicit_4x16_scalar, ::i2a::kernels::Isa::kScalar, 4, 16)
#if defined(__x86_64__)
#define I2A_CONV_GEMM_ISA_KERNELS(X)                                                                     \
  X(conv_implicit, conv2d_f32_fma_k256_implicit_6x16_avx2, ::i2a::kernels::Isa::kAvx2, 6, 16)           \
  X(conv_implicit, conv2d_f32_fma_k256_implicit_12x32_avx512, ::i2a::kernels::Isa::kAvx512, 12, 32)
#elif defined(__aarch64__)
#define I2A_CONV_GEMM_ISA_KERNELS(X) \
  X(conv_implicit, conv2d_f32_fma_k256_implicit_6x16_neon, ::i2a::kernels::Isa::kNeon, 6, 16)
#else
#define I2A_CONV_GEMM_ISA_KERNELS(X)
#endif
#define I2A_CONV_GEMM_KERNELS(X) I2A_CONV_GEMM_PORTABLE_KERNELS(X) I2A_CONV_GEMM_ISA_KERNELS(X)

// Column-panel packers of the implicit-GEMM convolution (conv_gemm.h), all
// giving pack_conv_panel's floats: X(family, function, isa).
#if defined(__x86_64__)
#define I2A_CONV_PACK_ISA_KERNELS(X)                                     \
  X(conv_pack, pack_conv_panel_avx2, ::i2a::kernels::Isa::kAvx2)         \
  X(conv_pack, pack_conv_panel_avx512, ::i2a::kernels::Isa::kAvx512)
#else
#define I2A_CONV_PACK_ISA_KERNELS(X)
#endif
#define I2A_CONV_PACK_KERNELS(X) X(conv_pack, pack_conv_panel, ::i2a::kernels::Isa::kScalar) I2A_CONV_PACK_ISA_KERNELS(X)

// bf16 packed GEMMs (kernels/gemm/packed_gemm_bf16.h, the dp2_k256
// contract, the opt-in bf16 mode): X(family, function, isa, MR, NR). The
// AVX512-BF16 variant also needs kernels::cpu_has_avx512_bf16().
// AMX-BF16 (within a bound of the reference, not bit-equal; needs
// kernels::cpu_has_amx_bf16()): X(family, function, isa, MR, NR).
#if defined(__x86_64__)
#define I2A_PACKED_GEMM_BF16_AMX_KERNELS(X) \
  X(gemm_packed_bf16, gemm_bf16_amx_k256_packed_32x32_amx, ::i2a::kernels::Isa::kAvx512, 32, 32)
#else
#define I2A_PACKED_GEMM_BF16_AMX_KERNELS(X)
#endif
#if defined(__x86_64__)
#define I2A_PACKED_GEMM_BF16_ISA_KERNELS(X) \
  X(gemm_packed_bf16, gemm_bf16_dp2_k256_packed_12x32_avx512bf16, ::i2a::kernels::Isa::kAvx512, 12, 32)
#else
#define I2A_PACKED_GEMM_BF16_ISA_KERNELS(X)
#endif
#define I2A_PACKED_GEMM_BF16_KERNELS(X)                                                        \
  X(gemm_packed_bf16, gemm_bf16_dp2_k256_packed_1x32_scalar, ::i2a::kernels::Isa::kScalar, 1, 32) \
  I2A_PACKED_GEMM_BF16_ISA_KERNELS(X)
