// Synthetic policies: every tensor of a config's layout filled with seeded,
// deterministic random values (same config + seed -> same bytes), for
// benchmarks, tests and demos where no trained checkpoint is at hand.
//
// Values: weight matrices and conv kernels N(0, 1/fan_in) (variance
// preserving, so activations stay O(1) through the paper-size network),
// LayerNorm gains 1 + N(0, 0.1^2), biases N(0, 0.05^2), noise schedules
// computed as the reference does (noise_schedule.h). Normal draws come from
// SplitMix64 (seeded with seed and the tensor's index) through Box-Muller.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "model_format/policy_config.h"
#include "model_format/policy_writer.h"

namespace i2a::model_format {

// Also sets config.source_* and exporter_version to describe the synthesis.
std::vector<WriterTensor> synthesize_tensors(PolicyConfig* config, uint64_t seed);

}  // namespace i2a::model_format
