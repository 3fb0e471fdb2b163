#include "model_format/synthetic_policy.h"

#include <cmath>
#include <cstring>

#include "common/splitmix64.h"
#include "model_format/noise_schedule.h"
#include "model_format/policy_layout.h"
#include "model_format/sha256.h"

namespace i2a::model_format {
namespace {

std::vector<uint8_t> to_bytes(const std::vector<float>& v) {
  std::vector<uint8_t> b(v.size() * 4);
  std::memcpy(b.data(), v.data(), b.size());
  return b;
}

}  // namespace

std::vector<WriterTensor> synthesize_tensors(PolicyConfig* config, uint64_t seed) {
  const std::string description = std::string("i2a synth ") + architecture_name(config->architecture) + " F=" +
                                  std::to_string(config->embedding_dim) + " width=" + std::to_string(config->backbone_width) +
                                  " seed=" + std::to_string(seed);
  config->source_name = description;
  config->source_sha256 = sha256_hex(description.data(), description.size());
  if (config->exporter_version.empty()) config->exporter_version = "i2a synth 0.1.0";

  const NoiseSchedule pos = scaled_linear_schedule(config->diffusion.train_timesteps, config->diffusion.position_beta_start,
                                                   config->diffusion.position_beta_end);
  const NoiseSchedule rot = squaredcos_cap_v2_schedule(config->diffusion.train_timesteps);

  std::vector<WriterTensor> out;
  const std::vector<ExpectedTensor> layout = expected_tensors(*config);
  for (size_t index = 0; index < layout.size(); ++index) {
    const ExpectedTensor& e = layout[index];
    uint64_t count = 1;
    for (uint64_t d : e.shape) count *= d;
    std::vector<float> values(count);
    SplitMix64 rng(seed * 0x100000001b3ULL + index);
    const uint64_t fan_in = e.shape.size() > 1 ? count / e.shape[0] : 1;
    switch (e.init) {
      case ExpectedTensor::Init::kFanIn: {
        const double sd = 1.0 / std::sqrt(static_cast<double>(fan_in));
        for (float& v : values) v = static_cast<float>(sd * rng.normal());
        break;
      }
      case ExpectedTensor::Init::kOnes:
        for (float& v : values) v = static_cast<float>(1.0 + 0.1 * rng.normal());
        break;
      case ExpectedTensor::Init::kSmall:
        for (float& v : values) v = static_cast<float>(0.05 * rng.normal());
        break;
      case ExpectedTensor::Init::kZeros:
        break;
      case ExpectedTensor::Init::kSchedule: {
        const bool is_pos = e.name.find(".position.") != std::string::npos;
        const bool is_betas = e.name.ends_with(".betas");
        const NoiseSchedule& s = is_pos ? pos : rot;
        values = is_betas ? s.betas : s.alphas_cumprod;
        break;
      }
    }
    out.push_back({e.name, e.dtype, e.shape, to_bytes(values)});
  }
  return out;
}

}  // namespace i2a::model_format
