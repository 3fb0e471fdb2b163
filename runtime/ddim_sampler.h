// The opt-in fewer-step sampler: deterministic DDIM (Song et al. 2021,
// eta = 0) over the trained schedule, as diffusers' DDIMScheduler.step with
// epsilon prediction, set_alpha_to_one, "leading" timestep spacing and
// use_clipped_model_output = false. Never the default: the trained sampler
// is the DDPM of ddpm_sampler.h (docs/runtime.md §10).
//
//   N steps over T trained timesteps (N divides T): ratio = T / N,
//   t_k = (N - 1 - k) * ratio, prev_t = t_k - ratio (the DDPM path's
//   spacing, so N = T visits the same timesteps T-1 .. 0);
//   abar_t = alphas_cumprod[t], abar_prev = alphas_cumprod[prev_t] or 1
//   x0   = clip((x - sqrt(1 - abar_t) * eps) / sqrt(abar_t), -r, r)
//          (clipped exactly as the DDPM path clips, when the policy clips)
//   prev = sqrt(abar_prev) * x0 + sqrt(1 - abar_prev) * eps
//          (eta = 0: no noise; eps is the head's, not re-derived from the
//          clipped x0)
// Every scalar is one float32 operation in the order written; nothing is
// fused. The last step (prev_t < 0, abar_prev = 1) returns x0 itself.
#pragma once

#include <cstdint>

#include "common/status.h"

namespace i2a::runtime {

struct DdimCoefficients {
  float sqrt_one_minus_abar = 0;       // sqrt(1 - abar_t)
  float sqrt_abar = 0;                 // sqrt(abar_t)
  float sqrt_abar_prev = 0;            // sqrt(abar_prev)
  float sqrt_one_minus_abar_prev = 0;  // sqrt(1 - abar_prev)
};

// N = 0, N > T, N not dividing T: an error naming `steps` and what is expected.
Status check_ddim_steps(int64_t steps, int64_t train_timesteps);

// alphas_cumprod: float32 table of length T; prev_t < 0 means "no previous".
DdimCoefficients ddim_coefficients(const float* alphas_cumprod, int64_t t, int64_t prev_t);

// n elements. x0_out may be nullptr; prev_out may alias x.
void ddim_step(const DdimCoefficients& c, bool clip, float clip_range, const float* x, const float* eps, int64_t n,
               float* x0_out, float* prev_out);

}  // namespace i2a::runtime
