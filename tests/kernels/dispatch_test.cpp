// The kernel table: filled once, I2A_ISA forces a variant, an unknown or
// unavailable ISA is an error that names it (never a silent fallback).
#include <gtest/gtest.h>

#include <cstdlib>

#include "kernels/dispatch.h"

namespace i2a::kernels {
namespace {

TEST(Dispatch, ScalarTableIsComplete) {
  ASSERT_TRUE(init_kernels_for(Isa::kScalar).is_ok());
  const KernelTable& t = kernel_table();
  EXPECT_EQ(t.isa, Isa::kScalar);
  EXPECT_NE(t.gemm_f32, nullptr);
  EXPECT_NE(t.gemm_f32_acc64, nullptr);
  EXPECT_NE(t.gemm_f32_fma_k256, nullptr);
  EXPECT_NE(t.im2col, nullptr);
  EXPECT_NE(t.avgpool, nullptr);
  EXPECT_NE(t.layernorm, nullptr);
  EXPECT_NE(t.softmax_rows, nullptr);
  EXPECT_NE(t.rotary_apply, nullptr);
  EXPECT_NE(t.attention_fused.fn, nullptr);
  EXPECT_NE(t.bilinear_resize, nullptr);
}

TEST(Dispatch, EnvironmentOverride) {
  ASSERT_EQ(setenv("I2A_ISA", "scalar", 1), 0);
  EXPECT_TRUE(init_kernels().is_ok());
  EXPECT_EQ(kernel_table().isa, Isa::kScalar);

  // Every built ISA: accepted exactly when the CPU supports it; a refusal
  // names the ISA.
  for (Isa isa : {Isa::kAvx2, Isa::kAvx512, Isa::kNeon}) {
    ASSERT_EQ(setenv("I2A_ISA", isa_name(isa), 1), 0);
    const Status forced = init_kernels();
    EXPECT_EQ(forced.is_ok(), isa_supported(isa)) << isa_name(isa);
    if (forced.is_ok()) {
      EXPECT_EQ(kernel_table().isa, isa);
    } else {
      EXPECT_NE(forced.message().find(isa_name(isa)), std::string::npos) << forced.message();
    }
  }
  Status st = Status::ok();

  ASSERT_EQ(setenv("I2A_ISA", "sse9", 1), 0);
  st = init_kernels();
  EXPECT_FALSE(st.is_ok());
  EXPECT_NE(st.message().find("sse9"), std::string::npos) << st.message();
  ASSERT_EQ(unsetenv("I2A_ISA"), 0);
  EXPECT_TRUE(init_kernels_for(best_isa()).is_ok());
  EXPECT_EQ(kernel_table().isa, best_isa());
}

TEST(Dispatch, DefaultIsTheBestSupportedIsa) {
#if defined(__x86_64__)
  if (__builtin_cpu_supports("avx512f")) {
    EXPECT_EQ(best_isa(), Isa::kAvx512);
  } else if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) {
    EXPECT_EQ(best_isa(), Isa::kAvx2);
  }
#elif defined(__aarch64__)
  EXPECT_EQ(best_isa(), Isa::kNeon);
#endif
  EXPECT_TRUE(isa_supported(best_isa()));
}

}  // namespace
}  // namespace i2a::kernels
