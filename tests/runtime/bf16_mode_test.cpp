// The opt-in bf16 mode (EngineOptions::head_precision = kBf16): refused by
// name where the kernel table has no bf16 kernel; where it runs, the head's
// output stays close to fp32 but is not the same (the mode is really on),
// every weight was converted (no NaN sentinel survives), repeated runs and
// 1 vs 2 threads give the same bits, and it combines with the DDIM sampler;
// both kernels (AMX-BF16 where available, AVX512-BF16).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "kernels/dispatch.h"
#include "tests/runtime/runtime_test_support.h"

namespace i2a::runtime {
namespace {

using testing::CapturingObserver;
using testing::make_inputs;
using testing::rel_error;
using testing::tiny_config;
using testing::write_tiny_policy;

std::unique_ptr<Engine> engine_with(const std::string& path, const EngineOptions& o) {
  auto e = Engine::load(path);
  EXPECT_TRUE(e.is_ok()) << e.status().message();
  const Status st = e.value()->prepare(o);
  EXPECT_TRUE(st.is_ok()) << st.message();
  return std::move(e.value());
}

EngineOptions options(int threads, HeadPrecision p, int64_t B, int64_t L) {
  EngineOptions o;
  o.threads = threads;
  o.max_batch = B;
  o.max_traj_len = L;
  o.head_precision = p;
  return o;
}

TEST(Bf16Mode, RefusedByNameWhereTheKernelTableHasNoBf16Kernel) {
  const auto config = tiny_config(true, true, 2, 10);
  const std::string path = write_tiny_policy(config, 3, "bf16_refused");
  for (kernels::Isa isa : {kernels::Isa::kScalar, kernels::Isa::kAvx2, kernels::Isa::kNeon, kernels::Isa::kAvx512}) {
    if (!kernels::isa_supported(isa)) continue;
    ASSERT_TRUE(kernels::init_kernels_for(isa).is_ok());
    const bool runs = isa == kernels::Isa::kAvx512 && kernels::cpu_has_avx512_bf16();
    for (HeadPrecision p : {HeadPrecision::kBf16, HeadPrecision::kBf16Avx512}) {
      auto e = Engine::load(path);
      ASSERT_TRUE(e.is_ok());
      const Status st = e.value()->prepare(options(1, p, 1, 1));
      EXPECT_EQ(st.is_ok(), runs) << kernels::isa_name(isa) << ": " << st.message();
      if (!runs) {
        EXPECT_NE(st.message().find("prepare: precision bf16: needs AVX512-BF16"), std::string::npos)
            << st.message();
        EXPECT_FALSE(e.value()->prepared());
        // The default precision still prepares on the same engine.
        EXPECT_TRUE(e.value()->prepare(options(1, HeadPrecision::kFp32, 1, 1)).is_ok());
      }
    }
  }
  ASSERT_TRUE(kernels::init_kernels_for(kernels::best_isa()).is_ok());
}

class Bf16Engine : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(kernels::init_kernels_for(kernels::best_isa()).is_ok());
    if (kernels::kernel_table().gemm_packed_bf16.fn == nullptr)
      GTEST_SKIP() << "this CPU has no avx512_bf16: the bf16 mode is refused (tested above)";
  }
};

class Bf16Precisions : public Bf16Engine, public ::testing::WithParamInterface<HeadPrecision> {};

TEST_P(Bf16Precisions, CloseToFp32ButNotTheSameAndEveryWeightConverted) {
  const auto config = tiny_config(true, true, 2, 10);
  const std::string path = write_tiny_policy(config, 5, "bf16_close");
  const int64_t B = 2, L = 2;
  auto inputs = make_inputs(config, B, L, 8);
  auto fp32 = engine_with(path, options(1, HeadPrecision::kFp32, B, L));
  auto bf16 = engine_with(path, options(1, GetParam(), B, L));
  CapturingObserver of, ob;
  std::vector<float> a(static_cast<size_t>(B * L * 8)), b(a.size());
  NoiseSource n;
  n.seed = 4;
  ASSERT_TRUE(fp32->infer(inputs->inputs, n, a, &of).is_ok());
  ASSERT_TRUE(bf16->infer(inputs->inputs, n, b, &ob).is_ok());
  for (float v : b) ASSERT_TRUE(std::isfinite(v)) << "a Linear of the head was not converted (NaN sentinel)";
  for (const auto& [name, values] : ob.values)
    for (double v : values) ASSERT_TRUE(std::isfinite(v)) << name;
  EXPECT_NE(std::memcmp(a.data(), b.data(), a.size() * 4), 0) << "bf16 gave the fp32 bits: the mode is not on";
  // The encoder is float32 in both: identical.
  EXPECT_EQ(of.values["context_feats"], ob.values["context_feats"]);
  EXPECT_EQ(of.values["fps_feats"], ob.values["fps_feats"]);
  // The first head call reads the same x_T: its eps differs only by bf16 rounding.
  const size_t first = static_cast<size_t>(B * L * 10);
  const std::vector<double> ef(of.values["steps_eps"].begin(), of.values["steps_eps"].begin() + static_cast<long>(first));
  const std::vector<double> eb(ob.values["steps_eps"].begin(), ob.values["steps_eps"].begin() + static_cast<long>(first));
  const double err = rel_error(eb, ef);
  std::printf("bf16 head, first step: eps relative error %.3g against fp32\n", err);
  EXPECT_GT(err, 0.0);
  EXPECT_LT(err, 0.05);
}

TEST_P(Bf16Precisions, OneAndTwoThreadsAndRepeatedRunsGiveTheSameBitsAlsoWithDdim) {
  const auto config = tiny_config(true, true, 2, 10);
  const std::string path = write_tiny_policy(config, 11, "bf16_det");
  const int64_t B = 2, L = 3;
  auto inputs = make_inputs(config, B, L, 5);
  for (int64_t ddim : {int64_t{0}, int64_t{5}}) {
    SCOPED_TRACE(ddim > 0 ? "ddim:5" : "ddpm");
    EngineOptions o1 = options(1, GetParam(), B, L), o2 = options(2, GetParam(), B, L);
    if (ddim > 0) {
      o1.sampler = o2.sampler = SamplerMode::kDdim;
      o1.ddim_steps = o2.ddim_steps = ddim;
    }
    auto e1 = engine_with(path, o1);
    auto e2 = engine_with(path, o2);
    std::vector<float> a(static_cast<size_t>(B * L * 8)), b(a.size()), c(a.size());
    NoiseSource n;
    n.seed = 9;
    ASSERT_TRUE(e1->infer(inputs->inputs, n, a).is_ok());
    ASSERT_TRUE(e1->infer(inputs->inputs, n, b).is_ok());
    ASSERT_TRUE(e2->infer(inputs->inputs, n, c).is_ok());
    EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * 4), 0) << "repeated run differs";
    EXPECT_EQ(std::memcmp(a.data(), c.data(), a.size() * 4), 0) << "2 threads differ from 1";
    for (float v : a) ASSERT_TRUE(std::isfinite(v));
  }
}

// kBf16 runs AMX tiles where the CPU and OS allow them (else the same
// AVX512-BF16 kernel as kBf16Avx512).
INSTANTIATE_TEST_SUITE_P(Kernels, Bf16Precisions, ::testing::Values(HeadPrecision::kBf16, HeadPrecision::kBf16Avx512),
                         [](const ::testing::TestParamInfo<HeadPrecision>& p) {
                           return std::string(p.param == HeadPrecision::kBf16 ? "Bf16" : "Bf16Avx512");
                         });

}  // namespace
}  // namespace i2a::runtime
