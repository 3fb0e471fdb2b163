#include "runtime/ddim_sampler.h"

#include <cmath>
#include <string>

namespace i2a::runtime {

Status check_ddim_steps(int64_t steps, int64_t train_timesteps) {
  if (steps < 1 || steps > train_timesteps || train_timesteps % steps != 0) {
    return Status::error("sampler ddim: steps " + std::to_string(steps) + " must be in 1.." +
                         std::to_string(train_timesteps) + " and divide the " + std::to_string(train_timesteps) +
                         " trained timesteps (evenly spaced timesteps)");
  }
  return Status::ok();
}

DdimCoefficients ddim_coefficients(const float* alphas_cumprod, int64_t t, int64_t prev_t) {
  const float abar_t = alphas_cumprod[t];
  const float abar_prev = prev_t >= 0 ? alphas_cumprod[prev_t] : 1.0f;
  DdimCoefficients c;
  c.sqrt_one_minus_abar = std::sqrt(1.0f - abar_t);
  c.sqrt_abar = std::sqrt(abar_t);
  c.sqrt_abar_prev = std::sqrt(abar_prev);
  c.sqrt_one_minus_abar_prev = std::sqrt(1.0f - abar_prev);
  return c;
}

void ddim_step(const DdimCoefficients& c, bool clip, float clip_range, const float* x, const float* eps, int64_t n,
               float* x0_out, float* prev_out) {
  for (int64_t i = 0; i < n; ++i) {
    const float scaled_eps = c.sqrt_one_minus_abar * eps[i];
    float x0 = (x[i] - scaled_eps) / c.sqrt_abar;
    if (clip) x0 = x0 < -clip_range ? -clip_range : (x0 > clip_range ? clip_range : x0);
    if (x0_out != nullptr) x0_out[i] = x0;
    const float direction = c.sqrt_one_minus_abar_prev * eps[i];
    prev_out[i] = c.sqrt_abar_prev * x0 + direction;
  }
}

}  // namespace i2a::runtime
