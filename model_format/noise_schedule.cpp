#include "model_format/noise_schedule.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace i2a::model_format {
namespace {

// alphas_cumprod = cumprod(1 - betas): the factors are float32, the running
// product is accumulated in double (torch's CPU accumulate type) and each
// partial product stored as float32.
std::vector<float> cumulative_alphas(const std::vector<float>& betas) {
  std::vector<float> out(betas.size());
  double acc = 1.0;
  for (size_t i = 0; i < betas.size(); ++i) {
    const float alpha = 1.0f - betas[i];
    acc *= static_cast<double>(alpha);
    out[i] = static_cast<float>(acc);
  }
  return out;
}

}  // namespace

NoiseSchedule scaled_linear_schedule(uint32_t timesteps, double beta_start, double beta_end) {
  NoiseSchedule s;
  s.betas.resize(timesteps);
  // torch.linspace in float32, as torch's CPU kernel evaluates it: step in
  // float32; blocks of 8 lanes (Vectorized<float>::arange) start at
  // start + step * i below the halfway point and at end - step * (T - 1 - i)
  // above it, lane k adding k * step to the block's base; the tail past the
  // last full block is evaluated element by element. Reproducing the blocks
  // matters: the naive formula differs by an ulp in a quarter of the entries.
  const auto start = static_cast<float>(std::sqrt(beta_start));
  const auto end = static_cast<float>(std::sqrt(beta_end));
  const float step = timesteps > 1 ? (end - start) / static_cast<float>(timesteps - 1) : 0.0f;
  const uint32_t halfway = timesteps / 2;
  auto element = [&](uint32_t i) {
    return i < halfway ? start + step * static_cast<float>(i) : end - step * static_cast<float>(timesteps - 1 - i);
  };
  constexpr uint32_t kLanes = 8;
  const uint32_t full = timesteps / kLanes * kLanes;
  for (uint32_t i = 0; i < timesteps; ++i) {
    float v;
    if (i < full) {
      const uint32_t block = i / kLanes * kLanes;
      v = element(block) + static_cast<float>(i - block) * step;
    } else {
      v = element(i);
    }
    s.betas[i] = v * v;
  }
  s.alphas_cumprod = cumulative_alphas(s.betas);
  return s;
}

NoiseSchedule squaredcos_cap_v2_schedule(uint32_t timesteps) {
  NoiseSchedule s;
  s.betas.resize(timesteps);
  auto alpha_bar = [](double t) {
    const double c = std::cos((t + 0.008) / 1.008 * std::numbers::pi / 2.0);
    return c * c;
  };
  for (uint32_t i = 0; i < timesteps; ++i) {
    const double t1 = static_cast<double>(i) / timesteps;
    const double t2 = static_cast<double>(i + 1) / timesteps;
    s.betas[i] = static_cast<float>(std::min(1.0 - alpha_bar(t2) / alpha_bar(t1), 0.999));
  }
  s.alphas_cumprod = cumulative_alphas(s.betas);
  return s;
}

}  // namespace i2a::model_format
