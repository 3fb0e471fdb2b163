#include "goal/file_io.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <system_error>

namespace i2a::goal {

Status read_file_bytes(const std::string& path, size_t max_bytes, std::string* out) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) return Status::error("'" + path + "': cannot open file (" + std::strerror(errno) + ")");
  out->clear();
  char buf[1 << 16];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) {
    if (out->size() + n > max_bytes) {
      std::fclose(f);
      return Status::error("'" + path + "': larger than the limit of " + std::to_string(max_bytes) + " bytes");
    }
    out->append(buf, n);
  }
  const bool err = std::ferror(f) != 0;
  std::fclose(f);
  if (err) return Status::error("'" + path + "': read error");
  return Status::ok();
}

StagedOutputs::~StagedOutputs() {
  if (committed_) return;
  for (const std::string& name : names_) {
    std::error_code ec;
    std::filesystem::remove(partial_path(name), ec);
  }
}

std::string StagedOutputs::partial_path(const std::string& name) const { return dir_ + "/" + name + ".partial"; }

Status StagedOutputs::stage(const std::string& name, const std::string& bytes) {
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  if (ec) return Status::error("output directory '" + dir_ + "': " + ec.message());
  const std::string tmp = partial_path(name);
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (f == nullptr) return Status::error("output '" + tmp + "': cannot create (" + std::strerror(errno) + ")");
  names_.push_back(name);
  const size_t written = std::fwrite(bytes.data(), 1, bytes.size(), f);
  const bool ok = written == bytes.size() && std::fflush(f) == 0;
  if (std::fclose(f) != 0 || !ok) return Status::error("output '" + tmp + "': write failed");
  return Status::ok();
}

Status StagedOutputs::adopt(const std::string& name) {
  std::error_code ec;
  if (!std::filesystem::exists(partial_path(name), ec)) return Status::error("output '" + partial_path(name) + "': was not written");
  names_.push_back(name);
  return Status::ok();
}

Status StagedOutputs::commit() {
  for (const std::string& name : names_) {
    std::error_code ec;
    std::filesystem::rename(partial_path(name), dir_ + "/" + name, ec);
    if (ec) return Status::error("output '" + dir_ + "/" + name + "': rename failed: " + ec.message());
  }
  committed_ = true;
  return Status::ok();
}

}  // namespace i2a::goal
