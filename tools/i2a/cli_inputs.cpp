#include "tools/i2a/cli_inputs.h"

#include <cmath>
#include <cstdlib>

#include "common/npy.h"
#include "goal/ply_io.h"
#include "safety/chunk_io.h"

namespace i2a::cli {

// Comma-separated finite numbers, exactly `count` of them.
bool parse_list(const std::string& text, size_t count, std::vector<double>* out) {
  out->clear();
  size_t i = 0;
  while (i <= text.size()) {
    const size_t comma = text.find(',', i);
    const std::string token = text.substr(i, comma == std::string::npos ? std::string::npos : comma - i);
    char* end = nullptr;
    const double v = std::strtod(token.c_str(), &end);
    if (token.empty() || end != token.c_str() + token.size() || !std::isfinite(v)) return false;
    out->push_back(v);
    if (comma == std::string::npos) break;
    i = comma + 1;
  }
  return out->size() == count;
}

bool parse_number(const std::string& text, double* out) {
  char* end = nullptr;
  *out = std::strtod(text.c_str(), &end);
  return !text.empty() && end == text.c_str() + text.size() && std::isfinite(*out);
}

Result<std::vector<Eigen::Vector3d>> read_cloud(const std::string& path) {
  auto ends_with = [&](const char* ext) {
    const std::string e(ext);
    return path.size() >= e.size() && path.compare(path.size() - e.size(), e.size(), e) == 0;
  };
  if (ends_with(".ply")) {
    Result<goal::PointCloud> cloud = goal::read_ply(path);
    if (!cloud.is_ok()) return cloud.status();
    return std::move(cloud.value().points);
  }
  if (ends_with(".npy")) {
    Result<NpyArray> array = read_npy(path);
    if (!array.is_ok()) return array.status();
    return safety::cloud_from_npy(array.value(), path);
  }
  return Status::error("cloud '" + path + "': expected a .ply or .npy file");
}

}  // namespace i2a::cli
