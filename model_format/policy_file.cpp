#include "model_format/policy_file.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>
#include <xxhash.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <unordered_map>
#include <unordered_set>

#include "model_format/policy_format.h"
#include "model_format/policy_layout.h"
#include "model_format/policy_metadata.h"

namespace i2a::model_format {
namespace {

using namespace wire;

template <typename T>
T load(const uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

std::string hex(uint64_t v) {
  char buf[19];
  std::snprintf(buf, sizeof buf, "0x%016llx", static_cast<unsigned long long>(v));
  return buf;
}

Status fail(const std::string& what) { return Status::error(what); }

bool add_overflows(uint64_t a, uint64_t b, uint64_t* out) { return __builtin_add_overflow(a, b, out); }
bool mul_overflows(uint64_t a, uint64_t b, uint64_t* out) { return __builtin_mul_overflow(a, b, out); }

bool is_zero(const uint8_t* p, uint64_t n) {
  for (uint64_t i = 0; i < n; ++i)
    if (p[i] != 0) return false;
  return true;
}

bool valid_key(std::string_view k) {
  if (k.empty() || k.front() == '.' || k.back() == '.') return false;
  for (char ch : k)
    if (!((ch >= 'a' && ch <= 'z') || (ch >= '0' && ch <= '9') || ch == '_' || ch == '.')) return false;
  return true;
}

bool valid_name(std::string_view k) {
  if (k.empty()) return false;
  for (char ch : k)
    if (!((ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') || ch == '_' || ch == '.'))
      return false;
  return true;
}

// A bounds-checked forward reader over one section.
class Cursor {
 public:
  Cursor(const uint8_t* base, uint64_t size) : base_(base), size_(size) {}
  bool take(uint64_t n, const uint8_t** out) {
    if (n > size_ - pos_) return false;
    *out = base_ + pos_;
    pos_ += n;
    return true;
  }
  template <typename T>
  bool read(T* v) {
    const uint8_t* p;
    if (!take(sizeof(T), &p)) return false;
    *v = load<T>(p);
    return true;
  }
  uint64_t position() const { return pos_; }
  uint64_t remaining() const { return size_ - pos_; }

 private:
  const uint8_t* base_;
  uint64_t size_;
  uint64_t pos_ = 0;
};

Status check_header(const uint8_t* b, size_t size, FileSummary* s) {
  if (size < kHeaderSize)
    return fail("file is " + std::to_string(size) + " bytes, shorter than the 128-byte header (truncated or not a policy file)");
  if (std::memcmp(b + kOffMagic, kMagic, sizeof kMagic) != 0) return fail("bad magic: not an i2a policy file (expected 'I2APOLCY')");
  const auto bom = load<uint32_t>(b + kOffByteOrderMark);
  if (bom != kByteOrderMark)
    return fail("byte-order mark is " + hex(bom) + ", expected 0x01020304 (file written with another byte order?)");
  s->version_major = load<uint16_t>(b + kOffVersionMajor);
  s->version_minor = load<uint16_t>(b + kOffVersionMinor);
  if (s->version_major != kVersionMajor || s->version_minor > kVersionMinor)
    return fail("format version " + std::to_string(s->version_major) + "." + std::to_string(s->version_minor) +
                " is not supported by this reader (reads 1.0 up to 1." + std::to_string(kVersionMinor) + ")");
  s->header_checksum = load<uint64_t>(b + kOffHeaderChecksum);
  const uint64_t actual = XXH64(b, kOffHeaderChecksum, 0);
  if (actual != s->header_checksum)
    return fail("header checksum mismatch: stored " + hex(s->header_checksum) + ", computed " + hex(actual) + " (header corrupt)");
  if (load<uint32_t>(b + kOffHeaderSize) != kHeaderSize)
    return fail("header_size is " + std::to_string(load<uint32_t>(b + kOffHeaderSize)) + ", expected 128");
  if (load<uint32_t>(b + kOffAlignment) != kAlignment)
    return fail("alignment is " + std::to_string(load<uint32_t>(b + kOffAlignment)) + ", expected 64");
  if (load<uint64_t>(b + kOffFlags) != 0) return fail("flags are " + hex(load<uint64_t>(b + kOffFlags)) + ", expected 0 (no flags in format 1.0)");

  s->file_size = load<uint64_t>(b + kOffFileSize);
  if (s->file_size != size)
    return fail("file_size field says " + std::to_string(s->file_size) + " bytes but the file has " + std::to_string(size) +
                (size < s->file_size ? " (truncated)" : " (trailing bytes)"));
  const uint64_t meta_off = load<uint64_t>(b + kOffMetadataOffset);
  s->metadata_size = load<uint64_t>(b + kOffMetadataSize);
  const uint64_t table_off = load<uint64_t>(b + kOffTableOffset);
  s->table_size = load<uint64_t>(b + kOffTableSize);
  s->data_offset = load<uint64_t>(b + kOffDataOffset);
  s->data_size = load<uint64_t>(b + kOffDataSize);
  s->meta_checksum = load<uint64_t>(b + kOffMetaChecksum);
  s->data_checksum = load<uint64_t>(b + kOffDataChecksum);

  if (meta_off != kHeaderSize) return fail("metadata_offset is " + std::to_string(meta_off) + ", expected 128");
  uint64_t end = 0;
  if (add_overflows(meta_off, s->metadata_size, &end) || end > size)
    return fail("metadata section (" + std::to_string(s->metadata_size) + " bytes) runs past the end of the file");
  if (table_off != align_up(end)) return fail("table_offset is " + std::to_string(table_off) + ", expected " + std::to_string(align_up(end)));
  if (add_overflows(table_off, s->table_size, &end) || end > size)
    return fail("tensor table (" + std::to_string(s->table_size) + " bytes) runs past the end of the file");
  if (s->data_offset != align_up(end))
    return fail("data_offset is " + std::to_string(s->data_offset) + ", expected " + std::to_string(align_up(end)));
  if (s->data_offset > size) return fail("data section starts past the end of the file");
  if (s->data_size != size - s->data_offset)
    return fail("data_size is " + std::to_string(s->data_size) + ", expected file_size - data_offset = " +
                std::to_string(size - s->data_offset));
  // Padding between sections must be zero: it is covered by no checksum
  // field of its own, so the reader insists on a canonical file.
  if (!is_zero(b + meta_off + s->metadata_size, table_off - (meta_off + s->metadata_size)))
    return fail("non-zero padding after the metadata section");
  if (!is_zero(b + table_off + s->table_size, s->data_offset - (table_off + s->table_size)))
    return fail("non-zero padding after the tensor table");
  return Status::ok();
}

Status parse_metadata(const uint8_t* b, const FileSummary& s, uint64_t count, std::vector<MetadataEntry>* out) {
  if (count > 4096) return fail("metadata_count " + std::to_string(count) + " is implausible (format 1.0 has 46 keys)");
  Cursor cur(b + kHeaderSize, s.metadata_size);
  out->reserve(count);
  for (uint64_t i = 0; i < count; ++i) {
    const std::string where = "metadata entry " + std::to_string(i);
    uint16_t key_len = 0;
    const uint8_t* key = nullptr;
    if (!cur.read(&key_len) || key_len == 0 || key_len > kMaxNameLength || !cur.take(key_len, &key))
      return fail(where + ": truncated or bad key length");
    MetadataEntry e;
    e.key = std::string_view(reinterpret_cast<const char*>(key), key_len);
    if (!valid_key(e.key)) return fail(where + ": key is not of [a-z0-9_.]");
    uint8_t type = 0, reserved = 0;
    uint32_t n = 0;
    if (!cur.read(&type) || !cur.read(&reserved) || !cur.read(&n)) return fail("metadata '" + std::string(e.key) + "': truncated entry");
    if (type < 1 || type > 6) return fail("metadata '" + std::string(e.key) + "': unknown value type " + std::to_string(type));
    if (reserved != 0) return fail("metadata '" + std::string(e.key) + "': reserved byte is not 0");
    e.type = static_cast<ValueType>(type);
    e.count = n;
    const size_t elem = e.type == ValueType::kString ? 1
                        : (e.type == ValueType::kBool) ? 1
                        : (e.type == ValueType::kU32 || e.type == ValueType::kF32) ? 4 : 8;
    uint64_t bytes = 0;
    if (mul_overflows(n, elem, &bytes) || !cur.take(bytes, &e.value))
      return fail("metadata '" + std::string(e.key) + "': value of " + std::to_string(n) + " elements runs past the section");
    if (!out->empty() && !(out->back().key < e.key))
      return fail("metadata '" + std::string(e.key) + "': keys must be unique and sorted (follows '" + std::string(out->back().key) + "')");
    out->push_back(e);
  }
  if (cur.remaining() != 0)
    return fail("metadata section has " + std::to_string(cur.remaining()) + " bytes after its last entry");
  return Status::ok();
}

Status parse_table(const uint8_t* b, const FileSummary& s, uint64_t table_off, uint64_t count,
                   std::vector<TensorView>* out) {
  // Each entry takes at least 2 + 1 + 4 + 16 bytes, which bounds the count
  // by the table size before anything is reserved.
  if (count > s.table_size / 23) return fail("tensor_count " + std::to_string(count) + " does not fit a table of " + std::to_string(s.table_size) + " bytes");
  Cursor cur(b + table_off, s.table_size);
  out->reserve(count);
  uint64_t expected_offset = 0;
  std::unordered_set<std::string_view> names;
  for (uint64_t i = 0; i < count; ++i) {
    uint16_t name_len = 0;
    const uint8_t* name = nullptr;
    if (!cur.read(&name_len) || name_len == 0 || name_len > kMaxNameLength || !cur.take(name_len, &name))
      return fail("tensor table entry " + std::to_string(i) + ": truncated or bad name length");
    TensorView t;
    t.name = std::string_view(reinterpret_cast<const char*>(name), name_len);
    const std::string where = "tensor '" + std::string(t.name) + "'";
    if (!valid_name(t.name)) return fail("tensor table entry " + std::to_string(i) + ": name is not of [A-Za-z0-9_.]");
    if (!names.insert(t.name).second) return fail(where + ": duplicate name");
    uint8_t dtype = 0, layout = 0, ndim = 0, reserved = 0;
    if (!cur.read(&dtype) || !cur.read(&layout) || !cur.read(&ndim) || !cur.read(&reserved)) return fail(where + ": truncated entry");
    if (dtype_size(static_cast<DType>(dtype)) == 0) return fail(where + ": unknown dtype " + std::to_string(dtype));
    if (layout != 0) return fail(where + ": layout " + std::to_string(layout) + " is reserved for packed weights, not readable by format 1.0");
    if (ndim > kMaxDims) return fail(where + ": ndim " + std::to_string(ndim) + " exceeds 8");
    if (reserved != 0) return fail(where + ": reserved byte is not 0");
    t.dtype = static_cast<DType>(dtype);
    t.layout = Layout::kRowMajor;
    t.ndim = ndim;
    uint64_t elements = 1;
    for (uint32_t d = 0; d < ndim; ++d) {
      if (!cur.read(&t.dims[d])) return fail(where + ": truncated dims");
      if (t.dims[d] == 0) return fail(where + ": dimension " + std::to_string(d) + " is 0");
      if (mul_overflows(elements, t.dims[d], &elements)) return fail(where + ": element count overflows");
    }
    if (!cur.read(&t.offset) || !cur.read(&t.size)) return fail(where + ": truncated offset/size");
    uint64_t bytes = 0;
    if (mul_overflows(elements, dtype_size(t.dtype), &bytes) || bytes != t.size)
      return fail(where + ": size is " + std::to_string(t.size) + " bytes, shape " + t.shape_string() + " of " +
                  dtype_name(t.dtype) + " needs " + std::to_string(elements) + " x " + std::to_string(dtype_size(t.dtype)));
    if (t.offset != expected_offset)
      return fail(where + ": offset is " + std::to_string(t.offset) + ", expected the running padded sum " + std::to_string(expected_offset));
    uint64_t end = 0;
    if (add_overflows(t.offset, t.size, &end) || end > s.data_size)
      return fail(where + ": data [" + std::to_string(t.offset) + ", +" + std::to_string(t.size) + ") runs past the data section");
    expected_offset = align_up(end);
    t.data = b + s.data_offset + t.offset;
    out->push_back(t);
  }
  if (cur.remaining() != 0) return fail("tensor table has " + std::to_string(cur.remaining()) + " bytes after its last entry");
  if (expected_offset != s.data_size)
    return fail("data section is " + std::to_string(s.data_size) + " bytes, tensors end at " + std::to_string(expected_offset));
  // Padding between tensors must be zero.
  for (size_t i = 0; i < out->size(); ++i) {
    const TensorView& t = (*out)[i];
    const uint64_t pad_end = i + 1 < out->size() ? (*out)[i + 1].offset : s.data_size;
    if (!is_zero(b + s.data_offset + t.offset + t.size, pad_end - (t.offset + t.size)))
      return fail("tensor '" + std::string(t.name) + "': non-zero padding after its data");
  }
  return Status::ok();
}

Status check_layout(const PolicyConfig& config, std::span<const TensorView> tensors) {
  const std::vector<ExpectedTensor> expected = expected_tensors(config);
  std::unordered_map<std::string_view, const TensorView*> by_name;
  for (const TensorView& t : tensors) by_name.emplace(t.name, &t);
  for (const ExpectedTensor& e : expected) {
    auto it = by_name.find(e.name);
    if (it == by_name.end())
      return fail("tensor '" + e.name + "': missing (required by " + architecture_name(config.architecture) + " with this metadata)");
    const TensorView& t = *it->second;
    bool same = t.ndim == e.shape.size();
    for (size_t d = 0; same && d < e.shape.size(); ++d) same = t.dims[d] == e.shape[d];
    if (!same || t.dtype != e.dtype) {
      std::ostringstream want;
      want << '(';
      for (size_t d = 0; d < e.shape.size(); ++d) want << (d ? ", " : "") << e.shape[d];
      want << (e.shape.size() == 1 ? ",)" : ")");
      return fail("tensor '" + e.name + "': expected " + dtype_name(e.dtype) + " shape " + want.str() + ", got " +
                  dtype_name(t.dtype) + " shape " + t.shape_string());
    }
  }
  if (tensors.size() != expected.size()) {
    std::unordered_set<std::string_view> known;
    for (const ExpectedTensor& e : expected) known.insert(e.name);
    for (const TensorView& t : tensors)
      if (!known.count(t.name))
        return fail("tensor '" + std::string(t.name) + "': unexpected (not used by " + architecture_name(config.architecture) + ")");
  }
  return Status::ok();
}

// An IEEE float is NaN or Inf iff all its exponent bits are set. Scanning
// the bit patterns with a branch-free reduction keeps this at memory speed
// (it runs over every weight at every load); the slow path only locates the
// first bad element for the message.
template <typename Bits>
bool all_finite(const Bits* p, uint64_t n, Bits exponent_mask) {
  Bits bad = 0;
  for (uint64_t i = 0; i < n; ++i) bad |= static_cast<Bits>(((p[i] & exponent_mask) == exponent_mask) ? 1 : 0);
  return bad == 0;
}

Status check_finite(std::span<const TensorView> tensors) {
  for (const TensorView& t : tensors) {
    if (t.dtype != DType::kF32 && t.dtype != DType::kF64) continue;
    const uint64_t n = t.num_elements();
    // Tensor data is 64-byte aligned (SPEC §1), so these loads are aligned.
    const bool ok = t.dtype == DType::kF32 ? all_finite(static_cast<const uint32_t*>(t.data), n, uint32_t{0x7f800000u})
                                           : all_finite(static_cast<const uint64_t*>(t.data), n, uint64_t{0x7ff0000000000000ull});
    if (ok) continue;
    for (uint64_t i = 0; i < n; ++i) {
      const double v = t.dtype == DType::kF32 ? static_cast<double>(load<float>(static_cast<const uint8_t*>(t.data) + 4 * i))
                                              : load<double>(static_cast<const uint8_t*>(t.data) + 8 * i);
      if (!std::isfinite(v))
        return fail("tensor '" + std::string(t.name) + "': element " + std::to_string(i) + " is " + (std::isnan(v) ? "NaN" : "Inf"));
    }
  }
  return Status::ok();
}

}  // namespace

const char* dtype_name(DType d) {
  switch (d) {
    case DType::kF32: return "f32";
    case DType::kF64: return "f64";
    case DType::kI64: return "i64";
    case DType::kI32: return "i32";
    case DType::kU8: return "u8";
  }
  return "?";
}

size_t dtype_size(DType d) {
  switch (d) {
    case DType::kF32: return 4;
    case DType::kF64: return 8;
    case DType::kI64: return 8;
    case DType::kI32: return 4;
    case DType::kU8: return 1;
  }
  return 0;
}

const char* value_type_name(ValueType t) {
  switch (t) {
    case ValueType::kBool: return "bool";
    case ValueType::kU32: return "u32";
    case ValueType::kU64: return "u64";
    case ValueType::kF32: return "f32";
    case ValueType::kF64: return "f64";
    case ValueType::kString: return "string";
  }
  return "?";
}

uint64_t TensorView::num_elements() const {
  uint64_t n = 1;
  for (uint32_t i = 0; i < ndim; ++i) n *= dims[i];
  return n;
}

std::string TensorView::shape_string() const {
  std::ostringstream s;
  s << '(';
  for (uint32_t i = 0; i < ndim; ++i) s << (i ? ", " : "") << dims[i];
  s << (ndim == 1 ? ",)" : ")");
  return s.str();
}

std::string MetadataEntry::value_string() const {
  if (type == ValueType::kString) return std::string(reinterpret_cast<const char*>(value), count);
  std::ostringstream s;
  s.precision(17);
  if (count != 1) s << '[';
  for (uint32_t i = 0; i < count; ++i) {
    if (i) s << ", ";
    switch (type) {
      case ValueType::kBool: s << (value[i] ? "true" : "false"); break;
      case ValueType::kU32: s << load<uint32_t>(value + 4 * i); break;
      case ValueType::kU64: s << load<uint64_t>(value + 8 * i); break;
      case ValueType::kF32: s << load<float>(value + 4 * i); break;
      case ValueType::kF64: s << load<double>(value + 8 * i); break;
      case ValueType::kString: break;
    }
  }
  if (count != 1) s << ']';
  return s.str();
}

PolicyFile::~PolicyFile() {
  if (mapping_ != nullptr) munmap(mapping_, size_);
}

const TensorView* PolicyFile::find(std::string_view name) const {
  for (const TensorView& t : tensors_)
    if (t.name == name) return &t;
  return nullptr;
}

Result<std::unique_ptr<PolicyFile>> PolicyFile::parse(std::unique_ptr<PolicyFile> file, const OpenOptions& options) {
  const uint8_t* b = file->bytes_;
  FileSummary& s = file->summary_;
  I2A_RETURN_IF_ERROR(check_header(b, file->size_, &s));
  const uint64_t actual_meta = XXH64(b + kHeaderSize, s.data_offset - kHeaderSize, 0);
  if (actual_meta != s.meta_checksum)
    return fail("metadata/table checksum mismatch: stored " + hex(s.meta_checksum) + ", computed " + hex(actual_meta) + " (file corrupt)");
  if (options.verify_data_checksum) {
    const uint64_t actual = XXH64(b + s.data_offset, s.data_size, 0);
    if (actual != s.data_checksum)
      return fail("data checksum mismatch: stored " + hex(s.data_checksum) + ", computed " + hex(actual) + " (tensor data corrupt)");
  }
  I2A_RETURN_IF_ERROR(parse_metadata(b, s, load<uint64_t>(b + kOffMetadataCount), &file->metadata_));
  I2A_RETURN_IF_ERROR(parse_table(b, s, load<uint64_t>(b + kOffTableOffset), load<uint64_t>(b + kOffTensorCount), &file->tensors_));
  I2A_RETURN_IF_ERROR(metadata_to_config(file->metadata_, &file->config_));
  if (s.version_minor < format_minor_for(file->config_.architecture))
    return fail(std::string("metadata 'general.architecture': '") + architecture_name(file->config_.architecture) +
                "' needs format 1." + std::to_string(format_minor_for(file->config_.architecture)) + ", the file says 1." +
                std::to_string(s.version_minor));
  I2A_RETURN_IF_ERROR(check_layout(file->config_, file->tensors_));
  if (options.check_finite) I2A_RETURN_IF_ERROR(check_finite(file->tensors_));
  return file;
}

Result<std::unique_ptr<PolicyFile>> PolicyFile::from_bytes(std::span<const uint8_t> bytes, const OpenOptions& options) {
  if (reinterpret_cast<uintptr_t>(bytes.data()) % kAlignment != 0)
    return fail("policy bytes must start on a 64-byte boundary");
  std::unique_ptr<PolicyFile> file(new PolicyFile());
  file->bytes_ = bytes.data();
  file->size_ = bytes.size();
  return parse(std::move(file), options);
}

Result<std::unique_ptr<PolicyFile>> PolicyFile::open(const std::string& path, const OpenOptions& options) {
  auto with_path = [&](const Status& st) { return st.with_context("policy '" + path + "': "); };
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return with_path(fail(std::string("cannot open: ") + std::strerror(errno)));
  struct stat st {};
  if (fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    return with_path(fail("not a regular file"));
  }
  const auto size = static_cast<size_t>(st.st_size);
  if (size < kHeaderSize) {
    ::close(fd);
    return with_path(fail("file is " + std::to_string(size) + " bytes, shorter than the 128-byte header (truncated or not a policy file)"));
  }
  // MAP_POPULATE faults every page in at once (cheaper than one fault per
  // page during validation) and, for the runtime, keeps page faults out of
  // the first inference.
  void* map = mmap(nullptr, size, PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
  ::close(fd);
  if (map == MAP_FAILED) return with_path(fail(std::string("mmap failed: ") + std::strerror(errno)));
  std::unique_ptr<PolicyFile> file(new PolicyFile());
  file->bytes_ = static_cast<const uint8_t*>(map);
  file->size_ = size;
  file->mapping_ = map;  // the destructor unmaps, also on a failed parse
  auto result = parse(std::move(file), options);
  if (!result.is_ok()) return with_path(result.status());
  return result;
}

}  // namespace i2a::model_format
