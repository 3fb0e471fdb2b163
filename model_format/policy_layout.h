// The exact tensor set a policy file holds for a given PolicyConfig: names
// (PyTorch state-dict keys without "module."), dtypes and shapes, in file
// order (SPEC §3). The reader checks files against it, i2a synth fills it
// with random weights, and the runtime binds its weights through it.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "model_format/policy_config.h"
#include "model_format/policy_file.h"

namespace i2a::model_format {

struct ExpectedTensor {
  std::string name;
  DType dtype = DType::kF32;
  std::vector<uint64_t> shape;

  // How i2a synth initialises it (SPEC says nothing about values; this only
  // keeps synthetic activations in a sane range).
  enum class Init : uint8_t { kFanIn, kOnes, kZeros, kSmall, kSchedule } init = Init::kFanIn;
};

std::vector<ExpectedTensor> expected_tensors(const PolicyConfig& config);

}  // namespace i2a::model_format
