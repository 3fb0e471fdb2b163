// DDPM noise schedules as the reference computes them (policy doc §9), for
// policies made without torch (i2a synth). Exported policies carry torch's
// own tables; these agree with them to within 1 ulp (torch's vectorised
// linspace rounds some entries differently), which the tests measure.
#pragma once

#include <cstdint>
#include <vector>

namespace i2a::model_format {

struct NoiseSchedule {
  std::vector<float> betas;
  std::vector<float> alphas_cumprod;
};

// scaled_linear: betas = float32(linspace(sqrt(start), sqrt(end), T))^2.
NoiseSchedule scaled_linear_schedule(uint32_t timesteps, double beta_start, double beta_end);
// squaredcos_cap_v2: betas_i = min(1 - abar((i+1)/T) / abar(i/T), 0.999) in
// double, abar(s) = cos^2((s + 0.008) / 1.008 * pi / 2), cast to float32.
NoiseSchedule squaredcos_cap_v2_schedule(uint32_t timesteps);

}  // namespace i2a::model_format
