// The opt-in faster modes as the command line names them (i2a infer,
// i2a bench): "--sampler ddpm|ddim:N", "--precision fp32|bf16". Parsing
// only; prepare() checks N against the policy's schedule and bf16 against
// the CPU, and refuses them by name.
#pragma once

#include <string>
#include <string_view>

#include "common/status.h"
#include "kernels/dispatch.h"
#include "runtime/policy_engine.h"

namespace i2a::runtime {

// "ddpm" (the default, trained sampler) or "ddim:N" (N a positive decimal
// integer). Anything else is an error naming the text and the forms allowed.
Status parse_sampler_mode(std::string_view text, EngineOptions* options);

// "ddpm" or "ddim:N" for the options, for reports.
std::string sampler_mode_name(const EngineOptions& options);

// "fp32" (the default), "bf16" (AMX-BF16 where available, else AVX512-BF16)
// or "bf16-avx512"; anything else is an error naming the text.
Status parse_precision(std::string_view text, EngineOptions* options);
const char* precision_name(const EngineOptions& options);

// True for the default options (trained sampler, fp32): no opt-in mode.
bool is_default_mode(const EngineOptions& options);

// Which bf16 kernel prepare() picks for the options on this table, for
// reports: "", " (AMX-BF16 tiles)" or " (AVX512-BF16)".
const char* bf16_kernel_note(const EngineOptions& options, const kernels::KernelTable& k);

}  // namespace i2a::runtime
