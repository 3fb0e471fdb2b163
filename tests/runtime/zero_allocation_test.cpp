// A counting allocator (replaced operator new/delete and glibc malloc family)
// proves that, after prepare(), inferences allocate nothing: 1000 inferences
// of a tiny policy with 2 threads, and 3 of the official small size. Also
// reports the arena size of the paper configuration.
//
// Under ASan/TSan the sanitizer owns malloc; the counting tests then skip.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <new>

#include "tests/runtime/runtime_test_support.h"

#include "kernels/dispatch.h"
#include "tests/common/counting_allocator.h"

namespace i2a::runtime {
namespace {

using testing::make_inputs;
using testing::tiny_config;
using testing::write_tiny_policy;

long count_allocations_over(Engine& e, const PolicyInputs& in, int inferences, std::vector<float>& out) {
  NoiseSource n;
  g_allocations.store(0);
  g_counting.store(true);
  bool all_ok = true;
  for (int i = 0; i < inferences; ++i) {
    n.seed = static_cast<uint64_t>(i);
    all_ok = e.infer(in, n, out).is_ok() && all_ok;
  }
  g_counting.store(false);
  EXPECT_TRUE(all_ok);
  return g_allocations.load();
}

// The tiny policy loaded and prepared for B = 2, L = 2 on 2 threads (the
// three tests below); `o` may set an opt-in mode first.
std::unique_ptr<Engine> prepared_tiny_engine(const model_format::PolicyConfig& config, uint64_t seed,
                                             const std::string& name, EngineOptions o = {}) {
  auto e = Engine::load(write_tiny_policy(config, seed, name));
  EXPECT_TRUE(e.is_ok()) << e.status().message();
  if (!e.is_ok()) return nullptr;
  o.threads = 2;
  o.max_batch = 2;
  o.max_traj_len = 2;
  const Status st = e.value()->prepare(o);
  EXPECT_TRUE(st.is_ok()) << st.message();
  return st.is_ok() ? std::move(e.value()) : nullptr;
}

TEST(ZeroAllocation, CounterSeesAllocations) {
  if (!I2A_COUNTING_ALLOCATOR) GTEST_SKIP() << "counting allocator disabled under sanitizers";
  g_allocations.store(0);
  g_counting.store(true);
  auto* v = new std::vector<int>(100);
  void* m = std::malloc(10);
  g_counting.store(false);
  std::free(m);
  delete v;
  EXPECT_GE(g_allocations.load(), 3);  // the vector object, its buffer, malloc
}

TEST(ZeroAllocation, ThousandInferencesAfterPrepare) {
  if (!I2A_COUNTING_ALLOCATOR) GTEST_SKIP() << "counting allocator disabled under sanitizers";
  const auto config = tiny_config(true, true, 2, 10);
  const std::unique_ptr<Engine> e = prepared_tiny_engine(config, 21, "zero_alloc");
  ASSERT_NE(e, nullptr);
  auto inputs = make_inputs(config, 2, 2, 3);
  std::vector<float> out(32);
  const long n = count_allocations_over(*e, inputs->inputs, 1000, out);
  std::printf("allocations during 1000 inferences: %ld (arena %zu bytes)\n", n, e->arena_report().total_bytes);
  EXPECT_EQ(n, 0);
}

// The goal-anchor variant's per-step offsets live in the arena too.
TEST(ZeroAllocation, GoalAnchorVariantAfterPrepare) {
  if (!I2A_COUNTING_ALLOCATOR) GTEST_SKIP() << "counting allocator disabled under sanitizers";
  auto config = tiny_config(true, true, 2, 10);
  config.architecture = model_format::Architecture::kImagine2ActGoalAnchor;
  const std::unique_ptr<Engine> e = prepared_tiny_engine(config, 22, "zero_alloc_goal_anchor");
  ASSERT_NE(e, nullptr);
  auto inputs = make_inputs(config, 2, 2, 3);
  std::vector<float> out(32);
  const long n = count_allocations_over(*e, inputs->inputs, 300, out);
  std::printf("goal-anchor variant: allocations during 300 inferences: %ld\n", n);
  EXPECT_EQ(n, 0);
}

// The opt-in modes allocate nothing after prepare either.
TEST(ZeroAllocation, OptInModesAfterPrepare) {
  if (!I2A_COUNTING_ALLOCATOR) GTEST_SKIP() << "counting allocator disabled under sanitizers";
  const auto config = tiny_config(true, true, 2, 10);
  const std::string path = write_tiny_policy(config, 21, "zero_alloc_modes");
  auto e = Engine::load(path);
  ASSERT_TRUE(e.is_ok());
  EngineOptions o;
  o.threads = 2;
  o.max_batch = 2;
  o.max_traj_len = 2;
  o.sampler = SamplerMode::kDdim;
  o.ddim_steps = 5;
  ASSERT_TRUE(e.value()->prepare(o).is_ok());
  auto inputs = make_inputs(config, 2, 2, 3);
  std::vector<float> out(32);
  const long n = count_allocations_over(*e.value(), inputs->inputs, 300, out);
  std::printf("allocations during 300 inferences with sampler ddim:5: %ld\n", n);
  EXPECT_EQ(n, 0);
  if (kernels::kernel_table().gemm_packed_bf16.fn == nullptr) {
    std::printf("note: no avx512_bf16 on this CPU: the bf16 mode is not counted\n");
    return;
  }
  o.head_precision = HeadPrecision::kBf16;
  ASSERT_TRUE(e.value()->prepare(o).is_ok());
  const long n16 = count_allocations_over(*e.value(), inputs->inputs, 300, out);
  std::printf("allocations during 300 inferences with sampler ddim:5, precision bf16: %ld\n", n16);
  EXPECT_EQ(n16, 0);
}

TEST(ZeroAllocation, OfficialSmallSizeAndPaperArena) {
  if (!I2A_COUNTING_ALLOCATOR) GTEST_SKIP() << "counting allocator disabled under sanitizers";
  // The paper's sizes with seeded weights (i2a synth's synthesizer).
  for (const char* name : {"small", "paper"}) {
    model_format::PolicyConfig c = std::string(name) == "paper" ? model_format::paper_config() : model_format::small_config();
    c.bounds_min = {-0.3, -0.6, 0.7};
    c.bounds_max = {0.7, 0.6, 1.6};
    c.bounds_source = "test";
    const bool paper = std::string(name) == "paper";
    if (!paper) c.diffusion.inference_steps = 10;  // keep the test fast; same code path
    const std::string path = write_tiny_policy(c, 5, std::string("alloc_") + name);
    auto e = Engine::load(path);
    ASSERT_TRUE(e.is_ok()) << e.status().message();
    EngineOptions o;
    o.threads = 2;
    o.max_batch = 1;
    o.max_traj_len = 1;
    ASSERT_TRUE(e.value()->prepare(o).is_ok());
    const ArenaReport& r = e.value()->arena_report();
    std::printf("%s config (B=1, L=1): arena %.2f MiB = %.2f MiB packed weights + %.2f MiB planned activations (%zu buffers)\n",
                name, static_cast<double>(r.total_bytes) / 1048576.0, static_cast<double>(r.packed_weight_bytes) / 1048576.0,
                static_cast<double>(r.activation_bytes) / 1048576.0, r.buffers);
    EXPECT_LT(r.total_bytes, size_t{512} << 20);
    if (paper) {  // a paper-size inference belongs in bench/, not in a test
      e.value().reset();
      std::filesystem::remove(path);  // 100 MB
      continue;
    }
    auto inputs = make_inputs(c, 1, 1, 4);
    std::vector<float> out(8);
    const long n = count_allocations_over(*e.value(), inputs->inputs, 3, out);
    EXPECT_EQ(n, 0);
  }
}

}  // namespace
}  // namespace i2a::runtime
