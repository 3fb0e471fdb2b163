// Bit-identical results: repeated runs, 1 vs 2 threads, every architecture
// variant (Imagine2Act / plain 3D Diffuser Actor, 1 or 2 cameras, with or
// without instruction), batch > 1 and L > 1; a seed names a result (item b of
// a batch equals the same item run alone), seeded and injected noise agree.
#include <gtest/gtest.h>

#include "kernels/dispatch.h"

#include <cmath>
#include <cstring>

#include "runtime/philox_normal.h"
#include "tests/runtime/runtime_test_support.h"

namespace i2a::runtime {
namespace {

using testing::make_inputs;
using testing::tiny_config;
using testing::write_tiny_policy;

struct Variant {
  const char* name;
  bool imagine2act, instruction;
  uint32_t cameras;
};

std::unique_ptr<Engine> prepared_engine(const std::string& path, int threads, int64_t B, int64_t L,
                                        bool exact_backbone = false) {
  auto e = Engine::load(path);
  EXPECT_TRUE(e.is_ok()) << e.status().message();
  EngineOptions o;
  o.threads = threads;
  o.exact_backbone = exact_backbone;
  o.max_batch = B;
  o.max_traj_len = L;
  const Status st = e.value()->prepare(o);
  EXPECT_TRUE(st.is_ok()) << st.message();
  return std::move(e.value());
}

std::vector<float> run(Engine& e, const PolicyInputs& in, uint64_t seed, int64_t B, int64_t L) {
  std::vector<float> out(static_cast<size_t>(B * L * 8));
  NoiseSource n;
  n.seed = seed;
  const Status st = e.infer(in, n, out);
  EXPECT_TRUE(st.is_ok()) << st.message();
  return out;
}

class Determinism : public ::testing::TestWithParam<Variant> {};

TEST_P(Determinism, RepeatedRunsAndThreadCountsGiveTheSameBits) {
  const Variant v = GetParam();
  const auto config = tiny_config(v.imagine2act, v.instruction, v.cameras, 20);
  const std::string path = write_tiny_policy(config, 11, std::string("det_") + v.name);
  const int64_t B = 2, L = 3;
  auto inputs = make_inputs(config, B, L, 5);
  auto e1 = prepared_engine(path, 1, B, L);
  auto e2 = prepared_engine(path, 2, B, L);
  const auto a = run(*e1, inputs->inputs, 9, B, L);
  const auto b = run(*e1, inputs->inputs, 9, B, L);
  const auto c = run(*e2, inputs->inputs, 9, B, L);
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * 4), 0) << "repeated run differs";
  EXPECT_EQ(std::memcmp(a.data(), c.data(), a.size() * 4), 0) << "2 threads differ from 1";
  for (float x : a) ASSERT_TRUE(std::isfinite(x));
  const auto d = run(*e2, inputs->inputs, 10, B, L);
  EXPECT_NE(std::memcmp(a.data(), d.data(), a.size() * 4), 0) << "another seed gave the same result";
  // Quaternions are unit, openness a probability.
  for (int64_t r = 0; r < B * L; ++r) {
    const float* p = a.data() + r * 8;
    EXPECT_NEAR(p[3] * p[3] + p[4] * p[4] + p[5] * p[5] + p[6] * p[6], 1.0f, 1e-5f);
    EXPECT_GE(p[7], 0.0f);
    EXPECT_LE(p[7], 1.0f);
  }
}

INSTANTIATE_TEST_SUITE_P(Variants, Determinism,
                         ::testing::Values(Variant{"imagine2act", true, true, 2}, Variant{"diffuser_actor", false, true, 2},
                                           Variant{"no_instruction", true, false, 2}, Variant{"one_camera", true, true, 1}),
                         [](const auto& param_info) { return std::string(param_info.param.name); });

TEST(Determinism, ExactBackboneIsThreadIndependentAndCloseToTheFloatPath) {
  const auto config = tiny_config(true, true, 2, 20);
  const std::string path = write_tiny_policy(config, 11, "det_exact");
  const int64_t B = 1, L = 2;
  auto inputs = make_inputs(config, B, L, 5);
  auto e1 = prepared_engine(path, 1, B, L, true);
  auto e2 = prepared_engine(path, 2, B, L, true);
  auto f1 = prepared_engine(path, 1, B, L, false);
  const auto a = run(*e1, inputs->inputs, 9, B, L);
  const auto b = run(*e2, inputs->inputs, 9, B, L);
  const auto c = run(*f1, inputs->inputs, 9, B, L);
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * 4), 0) << "exact backbone: 2 threads differ from 1";
  for (size_t i = 0; i < a.size(); ++i) EXPECT_NEAR(a[i], c[i], 1e-3f) << "exact vs float32 backbone, element " << i;
}

// Every ISA's kernels follow the same per-element contracts, so the whole
// engine gives the same bits on each (the bound between two ISAs is 0).
TEST(Determinism, EveryIsaGivesTheSameBits) {
  const auto config = tiny_config(true, true, 2, 20);
  const std::string path = write_tiny_policy(config, 11, "det_isa");
  const int64_t B = 1, L = 1;
  auto inputs = make_inputs(config, B, L, 5);
  ASSERT_TRUE(kernels::init_kernels_for(kernels::best_isa()).is_ok());
  auto ref_engine = prepared_engine(path, 2, B, L);
  const auto want = run(*ref_engine, inputs->inputs, 3, B, L);
  for (kernels::Isa isa : {kernels::Isa::kAvx2, kernels::Isa::kAvx512, kernels::Isa::kNeon, kernels::Isa::kScalar}) {
    if (!kernels::isa_supported(isa) || isa == kernels::best_isa()) continue;
    ASSERT_TRUE(kernels::init_kernels_for(isa).is_ok());
    auto e = prepared_engine(path, 2, B, L);
    const auto got = run(*e, inputs->inputs, 3, B, L);
    EXPECT_EQ(std::memcmp(want.data(), got.data(), want.size() * 4), 0)
        << kernels::isa_name(isa) << " differs from " << kernels::isa_name(kernels::best_isa());
    // The engine keeps the table it was prepared with.
    ASSERT_TRUE(kernels::init_kernels_for(kernels::best_isa()).is_ok());
    const auto again = run(*e, inputs->inputs, 3, B, L);
    EXPECT_EQ(std::memcmp(want.data(), again.data(), want.size() * 4), 0) << kernels::isa_name(isa);
  }
  ASSERT_TRUE(kernels::init_kernels_for(kernels::best_isa()).is_ok());
}

// The head's fused attention (kernels/attention/fused_attention.h) is the
// packed-GEMM path's arithmetic per element: the same bits on every ISA,
// with 1 and 2 threads, B = 2 and L = 3 (query tiles of 3 and S rows).
TEST(Determinism, FusedAttentionGivesThePackedGemmPathsBits) {
  const auto config = tiny_config(true, true, 2, 20);
  const std::string path = write_tiny_policy(config, 11, "det_fused");
  const int64_t B = 2, L = 3;
  auto inputs = make_inputs(config, B, L, 5);
  for (kernels::Isa isa : {kernels::Isa::kScalar, kernels::Isa::kAvx2, kernels::Isa::kAvx512, kernels::Isa::kNeon}) {
    if (!kernels::isa_supported(isa)) continue;
    ASSERT_TRUE(kernels::init_kernels_for(isa).is_ok());
    for (int threads : {1, 2}) {
      std::vector<float> out[2];
      for (int reference = 0; reference < 2; ++reference) {
        auto e = Engine::load(path);
        ASSERT_TRUE(e.is_ok()) << e.status().message();
        EngineOptions o;
        o.threads = threads;
        o.max_batch = B;
        o.max_traj_len = L;
        o.reference_attention = reference == 1;
        ASSERT_TRUE(e.value()->prepare(o).is_ok());
        out[reference] = run(*e.value(), inputs->inputs, 9, B, L);
      }
      EXPECT_EQ(std::memcmp(out[0].data(), out[1].data(), out[0].size() * 4), 0)
          << kernels::isa_name(isa) << ", " << threads << " thread(s): fused attention differs from the packed GEMMs";
    }
  }
  ASSERT_TRUE(kernels::init_kernels_for(kernels::best_isa()).is_ok());
}

// --decisions: replaying the engine's own FPS picks changes no bit, other
// picks change the result, and bad decisions are refused by name.
TEST(Determinism, ReplayedFpsDecisions) {
  const auto config = tiny_config(true, true, 2, 20);
  const std::string path = write_tiny_policy(config, 11, "det_decisions");
  const int64_t B = 2, L = 1;
  auto inputs = make_inputs(config, B, L, 5);
  auto e = prepared_engine(path, 2, B, L);
  std::vector<float> own(static_cast<size_t>(B * L * 8));
  testing::CapturingObserver obs;
  NoiseSource n;
  n.seed = 4;
  ASSERT_TRUE(e->infer(inputs->inputs, n, own, &obs).is_ok());
  const std::vector<double>& picked = obs.values["fps_indices"];
  ASSERT_EQ(obs.shapes["fps_indices"].size(), 2u);
  const int64_t count = obs.shapes["fps_indices"][1];
  std::vector<int64_t> idx(picked.begin(), picked.end());
  InjectedDecisions dec{idx, B, count};
  n.decisions = &dec;
  std::vector<float> replayed(own.size()), other(own.size());
  ASSERT_TRUE(e->infer(inputs->inputs, n, replayed).is_ok());
  EXPECT_EQ(std::memcmp(own.data(), replayed.data(), own.size() * 4), 0) << "replaying the own picks changed bits";
  std::vector<int64_t> shifted = idx;
  for (int64_t& v : shifted) v = (v + 1) % (config.num_cameras * (config.image_height / 8) * (config.image_width / 8));
  InjectedDecisions dec2{shifted, B, count};
  n.decisions = &dec2;
  ASSERT_TRUE(e->infer(inputs->inputs, n, other).is_ok());
  EXPECT_NE(std::memcmp(own.data(), other.data(), own.size() * 4), 0) << "other picks gave the same result";
  // Wrong shape, index out of range: refused, nothing written.
  std::vector<float> untouched(own.size(), 123.0f);
  InjectedDecisions short_dec{std::span<const int64_t>(idx.data(), idx.size() - 1), B, count - 1};
  n.decisions = &short_dec;
  Status st = e->infer(inputs->inputs, n, untouched);
  EXPECT_FALSE(st.is_ok());
  EXPECT_NE(st.message().find("fps_indices"), std::string::npos) << st.message();
  std::vector<int64_t> bad = idx;
  bad[3] = 1 << 20;
  InjectedDecisions bad_dec{bad, B, count};
  n.decisions = &bad_dec;
  st = e->infer(inputs->inputs, n, untouched);
  EXPECT_FALSE(st.is_ok());
  EXPECT_NE(st.message().find("element 3"), std::string::npos) << st.message();
  for (float v : untouched) ASSERT_EQ(v, 123.0f);
}

TEST(Determinism, ASeedNamesAResultPerBatchItem) {
  const auto config = tiny_config(true, true, 2, 10);
  const std::string path = write_tiny_policy(config, 12, "seed_layout");
  auto both = make_inputs(config, 2, 2, 6);
  // Item 1 alone.
  auto single = make_inputs(config, 1, 2, 6);
  const size_t img = both->rgb.size() / 2, grip = both->curr_gripper.size() / 2, ins = both->instruction.size() / 2;
  std::memcpy(single->rgb.data(), both->rgb.data() + img, img * 4);
  std::memcpy(single->pcd.data(), both->pcd.data() + img, img * 4);
  std::memcpy(single->curr_gripper.data(), both->curr_gripper.data() + grip, grip * 4);
  std::memcpy(single->instruction.data(), both->instruction.data() + ins, ins * 4);
  std::memcpy(single->gt_matrix.data(), both->gt_matrix.data() + 16, 16 * 4);
  auto e = prepared_engine(path, 2, 2, 2);
  const auto batch = run(*e, both->inputs, 77, 2, 2);
  // The stream of item b is keyed by b: run the single item as item 1 by
  // replaying item 1's draws as injected noise.
  const int64_t steps = config.diffusion.inference_steps;
  std::vector<float> init(18), pos(static_cast<size_t>((steps - 1) * 6)), rot(static_cast<size_t>((steps - 1) * 12));
  fill_normals(77, 0, 1, init.data(), 18);
  for (int64_t k = 0; k + 1 < steps; ++k) {
    fill_normals(77, static_cast<uint32_t>(2 * k + 1), 1, pos.data() + k * 6, 6);
    fill_normals(77, static_cast<uint32_t>(2 * k + 2), 1, rot.data() + k * 12, 12);
  }
  InjectedNoise inj;
  inj.init = TensorSpan::of(init, {1, 2, 9});
  inj.pos_steps = TensorSpan::of(pos, {steps - 1, 1, 2, 3});
  inj.rot_steps = TensorSpan::of(rot, {steps - 1, 1, 2, 6});
  NoiseSource n;
  n.injected = &inj;
  std::vector<float> out(16);
  ASSERT_TRUE(e->infer(single->inputs, n, out).is_ok());
  EXPECT_EQ(std::memcmp(out.data(), batch.data() + 16, 16 * 4), 0) << "batch item 1 differs from the item run alone";
}

}  // namespace
}  // namespace i2a::runtime

namespace i2a::runtime {
namespace {

TEST(Determinism, StaticCameraCacheChangesNoBit) {
  const auto config = tiny_config(true, true, 2, 10);
  const std::string path = write_tiny_policy(config, 13, "camera_cache");
  auto cached = prepared_engine(path, 2, 1, 2);  // cache on (the default)
  auto fresh_engine = Engine::load(path);
  ASSERT_TRUE(fresh_engine.is_ok());
  EngineOptions o;
  o.max_batch = 1;
  o.max_traj_len = 2;
  o.cache_static_cameras = false;
  ASSERT_TRUE(fresh_engine.value()->prepare(o).is_ok());
  Engine& uncached = *fresh_engine.value();
  auto inputs = make_inputs(config, 1, 2, 31);
  for (int call = 0; call < 4; ++call) {
    SCOPED_TRACE("call " + std::to_string(call));
    if (call == 1) {
      // A new front view, the same goal: the goal camera comes from the cache.
      for (size_t i = 0; i < inputs->rgb.size() / 2; ++i) inputs->rgb[i] = 1.0f - inputs->rgb[i];
    }
    if (call == 3) inputs->rgb[inputs->rgb.size() - 1] += 0.25f;  // the goal image changes: recompute
    const auto a = run(*cached, inputs->inputs, 5 + static_cast<uint64_t>(call), 1, 2);
    const auto b = run(uncached, inputs->inputs, 5 + static_cast<uint64_t>(call), 1, 2);
    ASSERT_EQ(std::memcmp(a.data(), b.data(), a.size() * 4), 0);
    EXPECT_EQ(cached->last_timing().cameras_from_cache, (call == 1 || call == 2) ? 1 : 0);
    EXPECT_EQ(uncached.last_timing().cameras_from_cache, 0);
  }
}

}  // namespace
}  // namespace i2a::runtime
