// Fuzz target: the 4x4 text matrix parser (poses, extrinsics) and the rigidity
// check must never crash; an accepted matrix is finite and formats back to
// the same values.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "goal/matrix_text.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::string_view text(reinterpret_cast<const char*>(data), size);
  auto m = i2a::goal::parse_matrix4_text(text, "fuzz");
  if (m.is_ok()) {
    if (!m.value().allFinite()) __builtin_trap();
    (void)i2a::goal::check_rigid(m.value(), "fuzz");
    auto again = i2a::goal::parse_matrix4_text(i2a::goal::format_matrix4(m.value()), "again");
    if (!again.is_ok() || again.value() != m.value()) __builtin_trap();
  }
  return 0;
}
