// Fuzz target: the inputs of `i2a check` (safety/chunk_io.h). The first byte
// picks the parser: even, the joint-state text; odd, a .npy image read as a
// chunk (both quaternion orders) and as a cloud. Nothing may crash; what is
// accepted has the documented sizes.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "common/npy.h"
#include "safety/chunk_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const std::string_view rest(reinterpret_cast<const char*>(data) + 1, size - 1);
  if ((data[0] & 1) == 0) {
    (void)i2a::safety::parse_joint_text(rest, "fuzz");
    return 0;
  }
  auto array = i2a::parse_npy(rest, "fuzz");
  if (!array.is_ok()) return 0;
  for (auto layout : {i2a::safety::QuaternionLayout::kXyzw, i2a::safety::QuaternionLayout::kWxyz}) {
    auto chunk = i2a::safety::chunk_from_npy(array.value(), layout, "fuzz");
    if (chunk.is_ok() && (chunk.value().empty() || chunk.value().size() > 64)) __builtin_trap();
  }
  auto cloud = i2a::safety::cloud_from_npy(array.value(), "fuzz");
  if (cloud.is_ok() && static_cast<int64_t>(cloud.value().size()) * 3 != array.value().num_elements()) __builtin_trap();
  return 0;
}
