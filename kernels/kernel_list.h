// Every kernel variant, one X-macro list per family, included by the kernel
// tests and benchmarks so that no variant exists untested or unmeasured.
// I2A_KERNEL(family, function, isa)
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
#define I2A_SOFTMAX_KERNELS(X) X(softmax, softmax_rows_scalar, ::i2a::kernels::Isa::kScalar)
#define I2A_ROTARY_KERNELS(X) X(rotary, rotary_apply_scalar, ::i2a::kernels::Isa::kScalar)
#define I2A_BILINEAR_KERNELS(X) X(bilinear, bilinear_resize_scalar, ::i2a::kernels::Isa::kScalar)
