// One DDPM denoising step with the reference's float32 arithmetic (diffusers
// DDPMScheduler.step, epsilon prediction, variance "fixed_small"; policy doc
// §9). Every scalar below is a float32 operation rounded as PyTorch rounds
// its 0-dim tensor ops; nothing is fused.
//
//   abar_t = alphas_cumprod[t], abar_prev = alphas_cumprod[t - step] or 1
//   alpha_t = abar_t / abar_prev, beta_t = 1 - alpha_t      (recomputed)
//   x0   = clip((x - sqrt(1 - abar_t) * eps) / sqrt(abar_t), -r, r)
//   prev = (sqrt(abar_prev) * beta_t / (1 - abar_t)) * x0
//        + (sqrt(alpha_t) * (1 - abar_prev) / (1 - abar_t)) * x
//   t > 0: prev += sqrt(max((1 - abar_prev) / (1 - abar_t) * beta_t, 1e-20)) * z
#pragma once

#include <cstdint>

namespace i2a::runtime {

struct DdpmCoefficients {
  float sqrt_one_minus_abar = 0;  // sqrt(1 - abar_t)
  float sqrt_abar = 0;            // sqrt(abar_t)
  float x0_coeff = 0;
  float sample_coeff = 0;
  float noise_std = 0;
  bool add_noise = false;  // t > 0
};

// alphas_cumprod: float32 table of length T; prev_t < 0 means "no previous".
DdpmCoefficients ddpm_coefficients(const float* alphas_cumprod, int64_t t, int64_t prev_t);

// n elements; z may be nullptr when !c.add_noise. x0_out may be nullptr.
// prev_out may alias x (in-place update of the sample).
void ddpm_step(const DdpmCoefficients& c, bool clip, float clip_range, const float* x,
               const float* eps, const float* z, int64_t n, float* x0_out, float* prev_out);

}  // namespace i2a::runtime
