#include "world/instructions.h"

#include <cmath>

#include "common/splitmix64.h"
#include "world/scene.h"

namespace i2a::world {

std::vector<float> instruction_embedding(int instruction_id) {
  if (instruction_id < 0 || instruction_id >= kInstructionCount) return {};
  std::vector<float> e(static_cast<size_t>(kInstructionTokens) * kInstructionWidth, 0.0f);
  SplitMix64 rng(0x1257c11b0000ULL + static_cast<uint64_t>(instruction_id));
  const int tokens = 8 + instruction_id;
  // Unit-variance features scaled like layer-normed activations (std 1/sqrt(2)).
  for (int t = 0; t < tokens; ++t) {
    for (int k = 0; k < kInstructionWidth; ++k) {
      e[static_cast<size_t>(t) * kInstructionWidth + k] = static_cast<float>(rng.normal() * std::sqrt(0.5));
    }
  }
  return e;
}

}  // namespace i2a::world
