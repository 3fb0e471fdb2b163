#include "model_format/policy_writer.h"

#include <fcntl.h>
#include <unistd.h>
#include <xxhash.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>

#include "model_format/policy_format.h"
#include "model_format/policy_layout.h"

namespace i2a::model_format {
namespace {

using namespace wire;

template <typename T>
void put(std::vector<uint8_t>* out, T v) {
  uint8_t b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  out->insert(out->end(), b, b + sizeof(T));
}

template <typename T>
void store(std::vector<uint8_t>* out, size_t at, T v) {
  std::memcpy(out->data() + at, &v, sizeof(T));
}

void pad_to_alignment(std::vector<uint8_t>* out) { out->resize(align_up(out->size()), 0); }

// The lowest minor version that can hold these entries (SPEC §5): 1.1 for
// the vector-token architecture, 1.2 for the goal anchors, so every 1.0
// file is written as before.
uint16_t minor_version_for(const std::vector<RawMetadata>& metadata) {
  for (const Architecture a : {Architecture::kImagine2ActVectorToken, Architecture::kImagine2ActGoalAnchor}) {
    const std::string name = architecture_name(a);
    for (const RawMetadata& m : metadata) {
      if (m.key == "general.architecture" && m.value.size() == name.size() &&
          std::equal(m.value.begin(), m.value.end(), name.begin()))
        return format_minor_for(a);
    }
  }
  return 0;
}

}  // namespace

std::vector<uint8_t> serialize_policy(const std::vector<RawMetadata>& metadata, const std::vector<WriterTensor>& tensors) {
  std::vector<uint8_t> out(kHeaderSize, 0);

  for (const RawMetadata& m : metadata) {
    put<uint16_t>(&out, static_cast<uint16_t>(m.key.size()));
    out.insert(out.end(), m.key.begin(), m.key.end());
    put<uint8_t>(&out, static_cast<uint8_t>(m.type));
    put<uint8_t>(&out, 0);
    put<uint32_t>(&out, m.count);
    out.insert(out.end(), m.value.begin(), m.value.end());
  }
  const uint64_t metadata_size = out.size() - kHeaderSize;
  pad_to_alignment(&out);

  const uint64_t table_offset = out.size();
  uint64_t offset = 0;
  for (const WriterTensor& t : tensors) {
    put<uint16_t>(&out, static_cast<uint16_t>(t.name.size()));
    out.insert(out.end(), t.name.begin(), t.name.end());
    put<uint8_t>(&out, static_cast<uint8_t>(t.dtype));
    put<uint8_t>(&out, static_cast<uint8_t>(Layout::kRowMajor));
    put<uint8_t>(&out, static_cast<uint8_t>(t.shape.size()));
    put<uint8_t>(&out, 0);
    for (uint64_t d : t.shape) put<uint64_t>(&out, d);
    put<uint64_t>(&out, offset);
    put<uint64_t>(&out, t.bytes.size());
    offset = align_up(offset + t.bytes.size());
  }
  const uint64_t table_size = out.size() - table_offset;
  pad_to_alignment(&out);

  const uint64_t data_offset = out.size();
  for (const WriterTensor& t : tensors) {
    out.insert(out.end(), t.bytes.begin(), t.bytes.end());
    pad_to_alignment(&out);
  }
  const uint64_t file_size = out.size();

  std::memcpy(out.data() + kOffMagic, kMagic, sizeof kMagic);
  store<uint16_t>(&out, kOffVersionMajor, kVersionMajor);
  store<uint16_t>(&out, kOffVersionMinor, minor_version_for(metadata));
  store<uint32_t>(&out, kOffByteOrderMark, kByteOrderMark);
  store<uint32_t>(&out, kOffHeaderSize, kHeaderSize);
  store<uint32_t>(&out, kOffAlignment, kAlignment);
  store<uint64_t>(&out, kOffFileSize, file_size);
  store<uint64_t>(&out, kOffMetadataOffset, kHeaderSize);
  store<uint64_t>(&out, kOffMetadataSize, metadata_size);
  store<uint64_t>(&out, kOffMetadataCount, metadata.size());
  store<uint64_t>(&out, kOffTableOffset, table_offset);
  store<uint64_t>(&out, kOffTableSize, table_size);
  store<uint64_t>(&out, kOffTensorCount, tensors.size());
  store<uint64_t>(&out, kOffDataOffset, data_offset);
  store<uint64_t>(&out, kOffDataSize, file_size - data_offset);
  store<uint64_t>(&out, kOffMetaChecksum, XXH64(out.data() + kHeaderSize, data_offset - kHeaderSize, 0));
  store<uint64_t>(&out, kOffDataChecksum, XXH64(out.data() + data_offset, file_size - data_offset, 0));
  store<uint64_t>(&out, kOffFlags, 0);
  store<uint64_t>(&out, kOffHeaderChecksum, XXH64(out.data(), kOffHeaderChecksum, 0));
  return out;
}

Status write_policy_file(const std::string& path, const PolicyConfig& config, const std::vector<WriterTensor>& tensors) {
  I2A_RETURN_IF_ERROR(validate_config(config));
  const std::vector<ExpectedTensor> expected = expected_tensors(config);
  if (tensors.size() != expected.size())
    return Status::error("writer: " + std::to_string(tensors.size()) + " tensors given, the layout needs " + std::to_string(expected.size()));
  for (size_t i = 0; i < tensors.size(); ++i) {
    const WriterTensor& t = tensors[i];
    const ExpectedTensor& e = expected[i];
    uint64_t elements = 1;
    for (uint64_t d : t.shape) elements *= d;
    if (t.name != e.name || t.shape != e.shape || t.dtype != e.dtype || t.bytes.size() != elements * dtype_size(t.dtype))
      return Status::error("writer: tensor " + std::to_string(i) + " '" + t.name + "' does not match layout entry '" + e.name + "'");
  }
  const std::vector<uint8_t> bytes = serialize_policy(config_to_metadata(config), tensors);

  // Write to a temporary name and rename, so that readers never see a
  // partial file and a failed write leaves the old file in place.
  const std::string tmp = path + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return Status::error("cannot create '" + tmp + "': " + std::strerror(errno));
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      const std::string err = std::strerror(errno);
      ::close(fd);
      std::remove(tmp.c_str());
      return Status::error("write to '" + tmp + "' failed: " + err);
    }
    done += static_cast<size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    std::remove(tmp.c_str());
    return Status::error("cannot flush '" + tmp + "': " + std::strerror(errno));
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    return Status::error("cannot rename '" + tmp + "' to '" + path + "': " + std::strerror(errno));
  }
  return Status::ok();
}

}  // namespace i2a::model_format
