#include "runtime/ddpm_sampler.h"

#include <cmath>

namespace i2a::runtime {

DdpmCoefficients ddpm_coefficients(const float* alphas_cumprod, int64_t t, int64_t prev_t) {
  const float abar_t = alphas_cumprod[t];
  const float abar_prev = prev_t >= 0 ? alphas_cumprod[prev_t] : 1.0f;
  const float beta_prod_t = 1.0f - abar_t;
  const float beta_prod_prev = 1.0f - abar_prev;
  const float alpha_t = abar_t / abar_prev;
  const float beta_t = 1.0f - alpha_t;
  DdpmCoefficients c;
  c.sqrt_one_minus_abar = std::sqrt(beta_prod_t);
  c.sqrt_abar = std::sqrt(abar_t);
  c.x0_coeff = (std::sqrt(abar_prev) * beta_t) / beta_prod_t;
  c.sample_coeff = (std::sqrt(alpha_t) * beta_prod_prev) / beta_prod_t;
  float variance = (beta_prod_prev / beta_prod_t) * beta_t;
  if (!(variance >= 1e-20f)) variance = 1e-20f;
  c.noise_std = std::sqrt(variance);
  c.add_noise = t > 0;
  return c;
}

void ddpm_step(const DdpmCoefficients& c, bool clip, float clip_range, const float* x,
               const float* eps, const float* z, int64_t n, float* x0_out, float* prev_out) {
  for (int64_t i = 0; i < n; ++i) {
    const float scaled_eps = c.sqrt_one_minus_abar * eps[i];
    float x0 = (x[i] - scaled_eps) / c.sqrt_abar;
    if (clip) x0 = x0 < -clip_range ? -clip_range : (x0 > clip_range ? clip_range : x0);
    if (x0_out != nullptr) x0_out[i] = x0;
    const float a = c.x0_coeff * x0;
    const float b = c.sample_coeff * x[i];
    float prev = a + b;
    if (c.add_noise) prev = prev + c.noise_std * z[i];
    prev_out[i] = prev;
  }
}

}  // namespace i2a::runtime
