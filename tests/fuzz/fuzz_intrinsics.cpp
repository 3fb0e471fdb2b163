// Fuzz target: the "fx,fy,cx,cy" intrinsics parser must accept only four
// finite numbers with non-zero focal lengths, and never crash.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "goal/camera.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::string_view text(reinterpret_cast<const char*>(data), size);
  auto k = i2a::goal::parse_intrinsics(text);
  if (k.is_ok()) {
    const auto& v = k.value();
    if (!std::isfinite(v.fx) || !std::isfinite(v.fy) || !std::isfinite(v.cx) || !std::isfinite(v.cy)) __builtin_trap();
    if (v.fx == 0.0 || v.fy == 0.0) __builtin_trap();
  }
  return 0;
}
