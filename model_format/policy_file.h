// PolicyFile: a read-only, memory-mapped, fully validated i2a policy file.
//
// The format is specified in model_format/SPEC.md. open() maps the file,
// checks everything in SPEC §4 (framing, overflow-checked sizes and offsets,
// checksums, the exact metadata key set, the tensor set and shapes the
// architecture implies, finite weights) and either returns a PolicyFile or an
// error naming the field or tensor; on error nothing stays mapped or
// allocated. Tensor data is never copied: TensorView::data points into the
// mapping (64-byte aligned), valid for the PolicyFile's lifetime.
// Thread safety: a PolicyFile is immutable after open(); share it freely.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "common/status.h"
#include "model_format/policy_config.h"

namespace i2a::model_format {

enum class DType : uint8_t { kF32 = 1, kF64 = 2, kI64 = 3, kI32 = 4, kU8 = 5 };
enum class Layout : uint8_t { kRowMajor = 0 };
enum class ValueType : uint8_t { kBool = 1, kU32 = 2, kU64 = 3, kF32 = 4, kF64 = 5, kString = 6 };

constexpr size_t kMaxDims = 8;

const char* dtype_name(DType d);
size_t dtype_size(DType d);  // 0 for an unknown value
const char* value_type_name(ValueType t);

struct TensorView {
  std::string_view name;
  DType dtype = DType::kF32;
  Layout layout = Layout::kRowMajor;
  uint32_t ndim = 0;
  std::array<uint64_t, kMaxDims> dims{};
  uint64_t offset = 0;  // relative to the data section
  uint64_t size = 0;    // bytes
  const void* data = nullptr;

  uint64_t num_elements() const;
  uint64_t dim(size_t i) const { return dims[i]; }
  std::string shape_string() const;  // "(120, 9)"
  const float* f32() const { return static_cast<const float*>(data); }
};

struct MetadataEntry {
  std::string_view key;
  ValueType type = ValueType::kBool;
  uint32_t count = 0;
  const uint8_t* value = nullptr;  // count elements, little-endian, unaligned

  std::string value_string() const;  // printable form, arrays as [a, b]
};

struct FileSummary {
  uint16_t version_major = 0;
  uint16_t version_minor = 0;
  uint64_t file_size = 0;
  uint64_t metadata_size = 0;
  uint64_t table_size = 0;
  uint64_t data_offset = 0;
  uint64_t data_size = 0;
  uint64_t header_checksum = 0;
  uint64_t meta_checksum = 0;
  uint64_t data_checksum = 0;
};

struct OpenOptions {
  // Checksums and the finiteness scan touch every byte (~30-60 ms for a
  // paper-size file); they are on by default and can only be skipped for
  // benchmarks of the mapping itself.
  bool verify_data_checksum = true;
  bool check_finite = true;
};

class PolicyFile {
 public:
  static Result<std::unique_ptr<PolicyFile>> open(const std::string& path,
                                                  const OpenOptions& options = {});
  // Parses bytes the caller keeps alive for the PolicyFile's lifetime (tests,
  // fuzzing). The same checks as open(); `data` must be 64-byte aligned.
  static Result<std::unique_ptr<PolicyFile>> from_bytes(std::span<const uint8_t> bytes,
                                                        const OpenOptions& options = {});
  ~PolicyFile();
  PolicyFile(const PolicyFile&) = delete;
  PolicyFile& operator=(const PolicyFile&) = delete;

  const PolicyConfig& config() const { return config_; }
  const FileSummary& summary() const { return summary_; }
  std::span<const MetadataEntry> metadata() const { return metadata_; }
  std::span<const TensorView> tensors() const { return tensors_; }
  // nullptr when absent; a validated file holds every tensor the layout
  // (policy_layout.h) lists for its config.
  const TensorView* find(std::string_view name) const;

 private:
  PolicyFile() = default;
  static Result<std::unique_ptr<PolicyFile>> parse(std::unique_ptr<PolicyFile> file,
                                                   const OpenOptions& options);

  const uint8_t* bytes_ = nullptr;
  size_t size_ = 0;
  void* mapping_ = nullptr;  // non-null when we own an mmap
  PolicyConfig config_;
  FileSummary summary_;
  std::vector<MetadataEntry> metadata_;
  std::vector<TensorView> tensors_;
};

}  // namespace i2a::model_format
