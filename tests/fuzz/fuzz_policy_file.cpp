// Fuzz target: PolicyFile::from_bytes on arbitrary bytes. Each input is tried
// twice: as given, and with its three checksums recomputed, so mutations get
// past the checksums and reach the framing, metadata and layout checks.
#include <xxhash.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "model_format/policy_file.h"
#include "model_format/policy_format.h"

namespace {

void parse(const uint8_t* data, size_t size) {
  void* buf = std::aligned_alloc(64, (size + 64) / 64 * 64);
  if (size) std::memcpy(buf, data, size);
  auto result = i2a::model_format::PolicyFile::from_bytes({static_cast<const uint8_t*>(buf), size});
  if (result.is_ok()) {
    // An accepted file must describe tensors inside itself.
    for (const auto& t : result.value()->tensors()) {
      const auto* p = static_cast<const uint8_t*>(t.data);
      if (p < static_cast<uint8_t*>(buf) || p + t.size > static_cast<uint8_t*>(buf) + size) __builtin_trap();
    }
  }
  std::free(buf);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace i2a::model_format::wire;
  parse(data, size);
  if (size < kHeaderSize) return 0;
  uint8_t* copy = static_cast<uint8_t*>(std::malloc(size));
  std::memcpy(copy, data, size);
  uint64_t data_offset;
  std::memcpy(&data_offset, copy + kOffDataOffset, 8);
  if (data_offset < kHeaderSize || data_offset > size) data_offset = size;
  const uint64_t meta = XXH64(copy + kHeaderSize, data_offset - kHeaderSize, 0);
  const uint64_t body = XXH64(copy + data_offset, size - data_offset, 0);
  std::memcpy(copy + kOffMetaChecksum, &meta, 8);
  std::memcpy(copy + kOffDataChecksum, &body, 8);
  const uint64_t header = XXH64(copy, kOffHeaderChecksum, 0);
  std::memcpy(copy + kOffHeaderChecksum, &header, 8);
  parse(copy, size);
  std::free(copy);
  return 0;
}
