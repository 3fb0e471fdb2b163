// Fuzz target: the .npy parser must reject or accept any byte string cleanly.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "common/npy.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::string_view bytes(reinterpret_cast<const char*>(data), size);
  auto result = i2a::parse_npy(bytes, "fuzz");
  if (result.is_ok()) {
    // An accepted array must be self-consistent.
    const auto& a = result.value();
    if (static_cast<size_t>(a.num_elements()) * i2a::npy_dtype_size(a.dtype) != a.data.size()) __builtin_trap();
  }
  return 0;
}
