// Helpers for model_format tests: a tiny valid config, building policy bytes
// in memory, patching header fields and recomputing checksums.
#pragma once

#include <cstdint>
#include <cstring>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "model_format/policy_config.h"
#include "model_format/policy_file.h"
#include "model_format/policy_writer.h"

namespace i2a::model_format::testing {

// The smallest config the validator accepts in every dimension: a few KB.
PolicyConfig tiny_config();

struct TinyPolicy {
  PolicyConfig config;
  std::vector<RawMetadata> metadata;
  std::vector<WriterTensor> tensors;
  std::vector<uint8_t> bytes() const { return serialize_policy(metadata, tensors); }
};
TinyPolicy make_tiny_policy(uint64_t seed = 7);

// 64-byte-aligned copy of a byte string, as PolicyFile::from_bytes needs.
class AlignedBytes {
 public:
  explicit AlignedBytes(std::span<const uint8_t> bytes);
  ~AlignedBytes();
  AlignedBytes(const AlignedBytes&) = delete;
  AlignedBytes& operator=(const AlignedBytes&) = delete;
  std::span<const uint8_t> span() const { return {data_, size_}; }

 private:
  uint8_t* data_ = nullptr;
  size_t size_ = 0;
};

// Parses bytes and returns "" on success or the error message.
std::string load_error(std::span<const uint8_t> bytes);

template <typename T>
void poke(std::vector<uint8_t>* bytes, size_t offset, T value) {
  std::memcpy(bytes->data() + offset, &value, sizeof(T));
}
template <typename T>
T peek(const std::vector<uint8_t>& bytes, size_t offset) {
  T v;
  std::memcpy(&v, bytes.data() + offset, sizeof(T));
  return v;
}

// Recomputes the metadata/table, data and header checksums from the header's
// own (possibly corrupt) offsets, clamped to the buffer, so a test can reach
// the check behind the checksums.
void fix_checksums(std::vector<uint8_t>* bytes);

}  // namespace i2a::model_format::testing
