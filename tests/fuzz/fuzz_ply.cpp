// Fuzz target: the PLY parser must reject or accept any byte string cleanly;
// an accepted cloud must be self-consistent and finite.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "goal/ply_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::string_view bytes(reinterpret_cast<const char*>(data), size);
  auto result = i2a::goal::parse_ply(bytes, "fuzz");
  if (result.is_ok()) {
    const auto& c = result.value();
    if (c.empty()) __builtin_trap();
    if (!c.colors.empty() && c.colors.size() != c.points.size()) __builtin_trap();
    for (const auto& p : c.points) {
      if (!p.allFinite()) __builtin_trap();
    }
  }
  return 0;
}
