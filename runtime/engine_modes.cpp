#include "runtime/engine_modes.h"

#include <charconv>

namespace i2a::runtime {

Status parse_sampler_mode(std::string_view text, EngineOptions* options) {
  if (text == "ddpm") {
    options->sampler = SamplerMode::kDdpm;
    options->ddim_steps = 0;
    return Status::ok();
  }
  constexpr std::string_view prefix = "ddim:";
  if (text.substr(0, prefix.size()) == prefix) {
    const std::string_view digits = text.substr(prefix.size());
    int64_t steps = 0;
    const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), steps);
    if (!digits.empty() && ec == std::errc() && end == digits.data() + digits.size()) {
      options->sampler = SamplerMode::kDdim;
      options->ddim_steps = steps;
      return Status::ok();
    }
  }
  return Status::error("sampler '" + std::string(text) + "': expected ddpm or ddim:N (N steps, dividing the trained " +
                       "timesteps)");
}

Status parse_precision(std::string_view text, EngineOptions* options) {
  for (HeadPrecision p : {HeadPrecision::kFp32, HeadPrecision::kBf16, HeadPrecision::kBf16Avx512}) {
    EngineOptions named;
    named.head_precision = p;
    if (text == precision_name(named)) {
      options->head_precision = p;
      return Status::ok();
    }
  }
  return Status::error("precision '" + std::string(text) + "': expected fp32, bf16 or bf16-avx512");
}

const char* precision_name(const EngineOptions& options) {
  switch (options.head_precision) {
    case HeadPrecision::kBf16: return "bf16";
    case HeadPrecision::kBf16Avx512: return "bf16-avx512";
    case HeadPrecision::kFp32: break;
  }
  return "fp32";
}

bool is_default_mode(const EngineOptions& options) {
  return options.sampler == SamplerMode::kDdpm && options.head_precision == HeadPrecision::kFp32;
}

const char* bf16_kernel_note(const EngineOptions& options, const kernels::KernelTable& k) {
  if (options.head_precision == HeadPrecision::kFp32) return "";
#if defined(__x86_64__)
  if (options.head_precision == HeadPrecision::kBf16 && k.gemm_packed_bf16_amx.fn != nullptr &&
      kernels::amx_bf16_permitted())
    return " (AMX-BF16 tiles)";
#else
  (void)k;
#endif
  return " (AVX512-BF16)";
}

std::string sampler_mode_name(const EngineOptions& options) {
  if (options.sampler == SamplerMode::kDdim) return "ddim:" + std::to_string(options.ddim_steps);
  return "ddpm";
}

}  // namespace i2a::runtime
