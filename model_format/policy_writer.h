// PolicyWriter: writes a policy file (SPEC.md) from a PolicyConfig and tensor
// data. Used by i2a synth and by tests that build corrupt files; the Python
// exporter has its own writer (exporter/i2a_export/policy_file.py) producing
// the same bytes for the same input.
//
// Tensors must be added in the order of expected_tensors(config); write()
// refuses a tensor set the reader would reject, so a written file always
// loads. Output is deterministic: the same calls give the same bytes.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/status.h"
#include "model_format/policy_config.h"
#include "model_format/policy_file.h"

namespace i2a::model_format {

struct WriterTensor {
  std::string name;
  DType dtype = DType::kF32;
  std::vector<uint64_t> shape;
  std::vector<uint8_t> bytes;  // row-major, little-endian
};

// Metadata entries of a config, sorted by key (SPEC §2).
struct RawMetadata {
  std::string key;
  ValueType type;
  uint32_t count;
  std::vector<uint8_t> value;
};
std::vector<RawMetadata> config_to_metadata(const PolicyConfig& config);

// Serialises without any validation: the building block of corrupt-file
// tests. Offsets follow SPEC §1 (running padded sum, 64-byte alignment).
std::vector<uint8_t> serialize_policy(const std::vector<RawMetadata>& metadata,
                                      const std::vector<WriterTensor>& tensors);

// Validates (config and the tensor set against policy_layout.h), then writes
// atomically: to PATH.tmp, fsync, rename, so a crash never leaves half a file.
Status write_policy_file(const std::string& path, const PolicyConfig& config,
                         const std::vector<WriterTensor>& tensors);

}  // namespace i2a::model_format
