// The opt-in DDIM sampler (runtime/ddim_sampler.h, EngineOptions::sampler):
// its update against a hand computation in double, at the kernel level and
// at every step of a whole inference on a tiny policy; the timesteps it
// visits; the initial sample it shares with the DDPM path; determinism
// (repeated runs, 1 vs 2 threads); bad step counts refused by name.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

#include "model_format/policy_file.h"
#include "runtime/ddim_sampler.h"
#include "runtime/engine_modes.h"
#include "tests/runtime/runtime_test_support.h"

namespace i2a::runtime {
namespace {

using testing::CapturingObserver;
using testing::make_inputs;
using testing::tiny_config;
using testing::write_tiny_policy;

// The DDIM update (eta = 0) written out in double, independently of the
// float32 code: x0 = clip((x - sqrt(1 - a) e) / sqrt(a)), prev = sqrt(ap) x0 + sqrt(1 - ap) e.
void hand_ddim(double abar, double abar_prev, double x, double eps, bool clip, double* x0, double* prev) {
  double v = (x - std::sqrt(1.0 - abar) * eps) / std::sqrt(abar);
  if (clip) v = std::min(1.0, std::max(-1.0, v));
  *x0 = v;
  *prev = std::sqrt(abar_prev) * v + std::sqrt(1.0 - abar_prev) * eps;
}

TEST(DdimSampler, StepMatchesAHandComputation) {
  const uint64_t seed = 20261216;
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  const float abar[4] = {0.99f, 0.7f, 0.3f, 0.01f};
  for (int64_t t = 3; t >= 0; --t) {
    for (bool clip : {true, false}) {
      SCOPED_TRACE("seed " + std::to_string(seed) + ", t " + std::to_string(t) + (clip ? ", clipped" : ""));
      float x[64], eps[64], x0[64], prev[64];
      for (int i = 0; i < 64; ++i) x[i] = 2.0f * normal(rng), eps[i] = normal(rng);
      const DdimCoefficients c = ddim_coefficients(abar, t, t - 1);
      ddim_step(c, clip, 1.0f, x, eps, 64, x0, prev);
      const double ap = t > 0 ? static_cast<double>(abar[t - 1]) : 1.0;
      for (int i = 0; i < 64; ++i) {
        double hx0 = 0, hprev = 0;
        hand_ddim(abar[t], ap, x[i], eps[i], clip, &hx0, &hprev);
        // float32 arithmetic of a few operations; /sqrt(0.01) amplifies by 10.
        EXPECT_NEAR(x0[i], hx0, 1e-5 * (1.0 + std::fabs(hx0))) << "element " << i << " x " << x[i] << " eps " << eps[i];
        EXPECT_NEAR(prev[i], hprev, 1e-5 * (1.0 + std::fabs(hprev))) << "element " << i;
        if (clip) {
          EXPECT_LE(std::fabs(x0[i]), 1.0f);
        }
      }
      if (t == 0) {  // abar_prev = 1: the last step returns x0 itself
        EXPECT_EQ(std::memcmp(x0, prev, sizeof(x0)), 0);
      }
    }
  }
}

TEST(DdimSampler, InPlaceUpdateEqualsOutOfPlace) {
  const float abar[2] = {0.9f, 0.4f};
  float x[5] = {0.3f, -2.0f, 1.5f, 0.0f, -0.7f}, eps[5] = {0.1f, -0.5f, 2.0f, 0.3f, -1.0f}, prev[5];
  const DdimCoefficients c = ddim_coefficients(abar, 1, 0);
  ddim_step(c, true, 1.0f, x, eps, 5, nullptr, prev);
  ddim_step(c, true, 1.0f, x, eps, 5, nullptr, x);
  EXPECT_EQ(std::memcmp(x, prev, sizeof(x)), 0);
}

TEST(DdimSampler, RefusesBadStepCountsByName) {
  for (int64_t bad : {int64_t{0}, int64_t{-1}, int64_t{101}, int64_t{7}, int64_t{30}}) {
    const Status st = check_ddim_steps(bad, 100);
    ASSERT_FALSE(st.is_ok()) << bad;
    EXPECT_NE(st.message().find("ddim"), std::string::npos) << st.message();
    EXPECT_NE(st.message().find("steps " + std::to_string(bad)), std::string::npos) << st.message();
    EXPECT_NE(st.message().find("divide the 100 trained timesteps"), std::string::npos) << st.message();
  }
  for (int64_t good : {1, 2, 4, 5, 10, 20, 25, 50, 100}) EXPECT_TRUE(check_ddim_steps(good, 100).is_ok()) << good;
}

TEST(DdimSampler, CommandLineFormsAreParsedOrRefusedByName) {
  EngineOptions o;
  ASSERT_TRUE(parse_sampler_mode("ddim:10", &o).is_ok());
  EXPECT_EQ(o.sampler, SamplerMode::kDdim);
  EXPECT_EQ(o.ddim_steps, 10);
  EXPECT_EQ(sampler_mode_name(o), "ddim:10");
  ASSERT_TRUE(parse_sampler_mode("ddpm", &o).is_ok());
  EXPECT_EQ(o.sampler, SamplerMode::kDdpm);
  EXPECT_EQ(o.ddim_steps, 0);
  for (const char* bad : {"ddim", "ddim:", "ddim:x", "ddim:4x", "ddim:-", "DDIM:4", "fast", ""}) {
    const Status st = parse_sampler_mode(bad, &o);
    ASSERT_FALSE(st.is_ok()) << bad;
    EXPECT_NE(st.message().find(std::string("sampler '") + bad + "'"), std::string::npos) << st.message();
  }
}

std::unique_ptr<Engine> ddim_engine(const std::string& path, int threads, int64_t steps, int64_t B, int64_t L) {
  auto e = Engine::load(path);
  EXPECT_TRUE(e.is_ok()) << e.status().message();
  EngineOptions o;
  o.threads = threads;
  o.max_batch = B;
  o.max_traj_len = L;
  o.sampler = steps > 0 ? SamplerMode::kDdim : SamplerMode::kDdpm;
  o.ddim_steps = steps;
  const Status st = e.value()->prepare(o);
  EXPECT_TRUE(st.is_ok()) << st.message();
  return std::move(e.value());
}

TEST(DdimEngine, PrepareRefusesBadStepCountsByNameAndStaysUsable) {
  const auto config = tiny_config(true, true, 2, 10);
  const std::string path = write_tiny_policy(config, 3, "ddim_bad");
  auto e = Engine::load(path);
  ASSERT_TRUE(e.is_ok());
  EngineOptions o;
  o.max_traj_len = 1;
  o.sampler = SamplerMode::kDdim;
  for (int64_t bad : {int64_t{0}, int64_t{7}, int64_t{200}}) {
    o.ddim_steps = bad;
    const Status st = e.value()->prepare(o);
    ASSERT_FALSE(st.is_ok());
    EXPECT_NE(st.message().find("prepare: sampler ddim: steps " + std::to_string(bad)), std::string::npos)
        << st.message();
    EXPECT_FALSE(e.value()->prepared());
  }
  o.sampler = SamplerMode::kDdpm;
  o.ddim_steps = 5;
  const Status mixed = e.value()->prepare(o);
  ASSERT_FALSE(mixed.is_ok());
  EXPECT_NE(mixed.message().find("ddim_steps 5"), std::string::npos) << mixed.message();
  o.ddim_steps = 0;
  EXPECT_TRUE(e.value()->prepare(o).is_ok()) << "a refused mode must leave the engine preparable";
}

// A whole inference in DDIM mode: every step's x0 and next sample follow the
// hand computation from that step's recorded sample and head output, over
// the timesteps 75, 50, 25, 0 (N = 4 of T = 100), from the DDPM path's x_T.
TEST(DdimEngine, EveryStepFollowsTheHandComputedUpdate) {
  const auto config = tiny_config(true, true, 2, 10);
  ASSERT_EQ(config.diffusion.train_timesteps, 100u);
  const std::string path = write_tiny_policy(config, 5, "ddim_hand");
  auto file = model_format::PolicyFile::open(path);
  ASSERT_TRUE(file.is_ok()) << file.status().message();
  const float* abar_pos = file.value()->find("diffusion.position.alphas_cumprod")->f32();
  const float* abar_rot = file.value()->find("diffusion.rotation.alphas_cumprod")->f32();
  const int64_t B = 2, L = 2, N = 4;
  auto inputs = make_inputs(config, B, L, 8);
  auto ddim = ddim_engine(path, 1, N, B, L);
  auto ddpm = ddim_engine(path, 1, 0, B, L);
  CapturingObserver obs, ref_obs;
  std::vector<float> out(static_cast<size_t>(B * L * 8)), ref_out(out.size());
  NoiseSource noise;
  noise.seed = 77;
  ASSERT_TRUE(ddim->infer(inputs->inputs, noise, out, &obs).is_ok());
  ASSERT_TRUE(ddpm->infer(inputs->inputs, noise, ref_out, &ref_obs).is_ok());

  const auto& ts = obs.values["steps_timestep"];
  ASSERT_EQ(ts.size(), static_cast<size_t>(N * B));
  for (int64_t k = 0; k < N; ++k)
    for (int64_t b = 0; b < B; ++b) EXPECT_EQ(ts[static_cast<size_t>(k * B + b)], static_cast<double>(75 - 25 * k));
  ASSERT_EQ(obs.shapes["steps_eps"], (std::vector<int64_t>{N, B, L, 10}));
  ASSERT_EQ(ddim->last_step_times().size(), static_cast<size_t>(N));

  const auto& in = obs.values["steps_trajectory_in"];  // (N, B, L, 9)
  const auto& ref_in = ref_obs.values["steps_trajectory_in"];
  const int64_t rows = B * L;
  for (int64_t i = 0; i < rows * 9; ++i)
    ASSERT_EQ(in[static_cast<size_t>(i)], ref_in[static_cast<size_t>(i)]) << "x_T differs from the DDPM path's, " << i;

  const auto& eps = obs.values["steps_eps"];
  const auto& x0p = obs.values["steps_x0_pos"];
  const auto& x0r = obs.values["steps_x0_rot"];
  const auto& pp = obs.values["steps_prev_pos"];
  const auto& pr = obs.values["steps_prev_rot"];
  double worst = 0;
  for (int64_t k = 0; k < N; ++k) {
    const int64_t t = 75 - 25 * k;
    for (int64_t r = 0; r < rows; ++r)
      for (int64_t j = 0; j < 9; ++j) {
        const bool is_pos = j < 3;
        const float* abar = is_pos ? abar_pos : abar_rot;
        const double x = in[static_cast<size_t>((k * rows + r) * 9 + j)];
        const double e = eps[static_cast<size_t>((k * rows + r) * 10 + j)];
        double hx0 = 0, hprev = 0;
        hand_ddim(abar[t], t >= 25 ? static_cast<double>(abar[t - 25]) : 1.0, x, e, config.diffusion.clip_sample, &hx0,
                  &hprev);
        const size_t at = is_pos ? static_cast<size_t>((k * rows + r) * 3 + j) : static_cast<size_t>((k * rows + r) * 6 + j - 3);
        const double gx0 = is_pos ? x0p[at] : x0r[at];
        const double gprev = is_pos ? pp[at] : pr[at];
        SCOPED_TRACE("step " + std::to_string(k) + " (t " + std::to_string(t) + "), row " + std::to_string(r) +
                     ", component " + std::to_string(j));
        // /sqrt(abar) of the rotation schedule at t = 75 amplifies float32 rounding.
        const double tol_x0 = 1e-5 * (1.0 + std::fabs(hx0)) / std::sqrt(static_cast<double>(abar[t]));
        EXPECT_NEAR(gx0, hx0, tol_x0);
        EXPECT_NEAR(gprev, hprev, 1e-5 * (1.0 + std::fabs(hprev)) + tol_x0);
        worst = std::max(worst, std::fabs(gprev - hprev));
        if (k + 1 < N) {  // the next step starts from this one's sample, bit for bit
          EXPECT_EQ(in[static_cast<size_t>(((k + 1) * rows + r) * 9 + j)], gprev);
        } else {
          EXPECT_EQ(gprev, gx0) << "the last step must return x0";
        }
      }
  }
  std::printf("DDIM N = 4: worst |engine - hand computation| of the next sample %.3g\n", worst);
  EXPECT_NE(std::memcmp(out.data(), ref_out.data(), out.size() * 4), 0) << "DDIM gave the DDPM result";
}

TEST(DdimEngine, OneAndTwoThreadsAndRepeatedRunsGiveTheSameBits) {
  const auto config = tiny_config(true, true, 2, 10);
  const std::string path = write_tiny_policy(config, 11, "ddim_det");
  const int64_t B = 2, L = 3;
  auto inputs = make_inputs(config, B, L, 5);
  for (int64_t steps : {int64_t{1}, int64_t{5}, int64_t{20}}) {
    SCOPED_TRACE("ddim:" + std::to_string(steps));
    auto e1 = ddim_engine(path, 1, steps, B, L);
    auto e2 = ddim_engine(path, 2, steps, B, L);
    std::vector<float> a(static_cast<size_t>(B * L * 8)), b(a.size()), c(a.size()), d(a.size());
    NoiseSource n;
    n.seed = 9;
    ASSERT_TRUE(e1->infer(inputs->inputs, n, a).is_ok());
    ASSERT_TRUE(e1->infer(inputs->inputs, n, b).is_ok());
    ASSERT_TRUE(e2->infer(inputs->inputs, n, c).is_ok());
    EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * 4), 0) << "repeated run differs";
    EXPECT_EQ(std::memcmp(a.data(), c.data(), a.size() * 4), 0) << "2 threads differ from 1";
    for (float v : a) ASSERT_TRUE(std::isfinite(v));
    n.seed = 10;
    ASSERT_TRUE(e2->infer(inputs->inputs, n, d).is_ok());
    EXPECT_NE(std::memcmp(a.data(), d.data(), a.size() * 4), 0) << "another seed (another x_T) gave the same result";
  }
}

}  // namespace
}  // namespace i2a::runtime
