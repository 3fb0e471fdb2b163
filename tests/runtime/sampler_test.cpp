// The DDPM step against the official golden run: given the recorded sample,
// head output and noise of every one of the 100 steps, x0 and the next sample
// must equal the reference's float32 results bit for bit.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "runtime/ddpm_sampler.h"
#include "tests/runtime/runtime_test_support.h"

namespace i2a::runtime {
namespace {

using testing::golden_dir;
using testing::load_golden;

TEST(DdpmSampler, ReplaysTheOfficialRunBitForBit) {
  if (golden_dir().empty()) GTEST_SKIP() << "shared golden data (I2A_SHARED_DIR/fixtures/official/small) is absent";
  const NpyArray traj_in = load_golden("steps_trajectory_in");  // (100, 1, 2, 9)
  const NpyArray eps = load_golden("steps_eps");                // (100, 1, 2, 10)
  const NpyArray noise_pos = load_golden("noise_pos_steps");    // (99, 1, 2, 3)
  const NpyArray noise_rot = load_golden("noise_rot_steps");
  const NpyArray x0_pos = load_golden("steps_x0_pos"), x0_rot = load_golden("steps_x0_rot");
  const NpyArray prev_pos = load_golden("steps_prev_pos"), prev_rot = load_golden("steps_prev_rot");
  const NpyArray abar_pos = load_golden("sched_pos_alphas_cumprod"), abar_rot = load_golden("sched_rot_alphas_cumprod");
  const int64_t rows = 2;  // B * L
  for (int64_t k = 0; k < 100; ++k) {
    SCOPED_TRACE("step " + std::to_string(k));
    const int64_t t = 99 - k;
    float x_pos[6], x_rot[12], e_pos[6], e_rot[12];
    for (int64_t r = 0; r < rows; ++r) {
      std::memcpy(x_pos + r * 3, traj_in.f32() + (k * rows + r) * 9, 12);
      std::memcpy(x_rot + r * 6, traj_in.f32() + (k * rows + r) * 9 + 3, 24);
      std::memcpy(e_pos + r * 3, eps.f32() + (k * rows + r) * 10, 12);
      std::memcpy(e_rot + r * 6, eps.f32() + (k * rows + r) * 10 + 3, 24);
    }
    const DdpmCoefficients cp = ddpm_coefficients(abar_pos.f32(), t, t - 1);
    const DdpmCoefficients cr = ddpm_coefficients(abar_rot.f32(), t, t - 1);
    EXPECT_EQ(cp.add_noise, t > 0);
    float o_x0p[6], o_x0r[12], o_pp[6], o_pr[12];
    ddpm_step(cp, true, 1.0f, x_pos, e_pos, t > 0 ? noise_pos.f32() + k * rows * 3 : nullptr, rows * 3, o_x0p, o_pp);
    ddpm_step(cr, true, 1.0f, x_rot, e_rot, t > 0 ? noise_rot.f32() + k * rows * 6 : nullptr, rows * 6, o_x0r, o_pr);
    EXPECT_EQ(std::memcmp(o_x0p, x0_pos.f32() + k * rows * 3, sizeof(o_x0p)), 0);
    EXPECT_EQ(std::memcmp(o_x0r, x0_rot.f32() + k * rows * 6, sizeof(o_x0r)), 0);
    ASSERT_EQ(std::memcmp(o_pp, prev_pos.f32() + k * rows * 3, sizeof(o_pp)), 0);
    ASSERT_EQ(std::memcmp(o_pr, prev_rot.f32() + k * rows * 6, sizeof(o_pr)), 0);
  }
}

TEST(DdpmSampler, BetaIsRecomputedFromAlphaBar) {
  // abar = [0.9, 0.5]: at t = 1, alpha = 0.5 / 0.9 in float32, not 1 - beta[1].
  const float abar[2] = {0.9f, 0.5f};
  const DdpmCoefficients c = ddpm_coefficients(abar, 1, 0);
  const float alpha = 0.5f / 0.9f, beta = 1.0f - alpha;
  EXPECT_EQ(c.x0_coeff, (std::sqrt(0.9f) * beta) / (1.0f - 0.5f));
  EXPECT_EQ(c.sample_coeff, (std::sqrt(alpha) * (1.0f - 0.9f)) / (1.0f - 0.5f));
  EXPECT_EQ(c.noise_std, std::sqrt(((1.0f - 0.9f) / (1.0f - 0.5f)) * beta));
  const DdpmCoefficients last = ddpm_coefficients(abar, 0, -1);  // abar_prev = 1
  EXPECT_FALSE(last.add_noise);
  EXPECT_EQ(last.sample_coeff, 0.0f);  // 1 - abar_prev = 0
  // Clipping of x0 and no noise at t = 0.
  const float x[2] = {5.0f, -5.0f}, eps[2] = {0.0f, 0.0f};
  float x0[2], prev[2];
  ddpm_step(last, true, 1.0f, x, eps, nullptr, 2, x0, prev);
  EXPECT_EQ(x0[0], 1.0f);
  EXPECT_EQ(x0[1], -1.0f);
  EXPECT_EQ(prev[0], last.x0_coeff * 1.0f);
}

}  // namespace
}  // namespace i2a::runtime
