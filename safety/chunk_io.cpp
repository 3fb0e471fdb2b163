#include "safety/chunk_io.h"

#include <cerrno>
#include <cstdlib>


namespace i2a::safety {
namespace {

bool is_float(NpyDtype d) { return d == NpyDtype::kF32 || d == NpyDtype::kF64; }

double element(const NpyArray& a, int64_t i) {
  return a.dtype == NpyDtype::kF64 ? a.f64()[i] : static_cast<double>(a.f32()[i]);
}

}  // namespace

Result<std::vector<ChunkPose>> chunk_from_npy(const NpyArray& a, QuaternionLayout layout, const std::string& name) {
  const std::vector<int64_t>& s = a.shape;
  const bool batched = s.size() == 3 && s[0] == 1 && s[2] == 8;
  const bool flat = s.size() == 2 && s[1] == 8;
  if (!is_float(a.dtype)) return Status::error("chunk '" + name + "': expected float32 or float64, got " + npy_dtype_descr(a.dtype));
  if (!batched && !flat) {
    return Status::error("chunk '" + name + "': expected shape (1, L, 8) or (L, 8), got " + a.shape_string());
  }
  const int64_t length = batched ? s[1] : s[0];
  if (length < 1 || length > motion::JointPath::kMaxWaypoints) {
    return Status::error("chunk '" + name + "': expected 1 to " + std::to_string(motion::JointPath::kMaxWaypoints) +
                         " poses, got " + std::to_string(length));
  }
  std::vector<ChunkPose> poses(static_cast<size_t>(length));
  for (int64_t i = 0; i < length; ++i) {
    const int64_t o = i * 8;
    ChunkPose& p = poses[static_cast<size_t>(i)];
    p.position = Eigen::Vector3d(element(a, o), element(a, o + 1), element(a, o + 2));
    if (layout == QuaternionLayout::kXyzw) {
      p.quaternion_xyzw = Eigen::Vector4d(element(a, o + 3), element(a, o + 4), element(a, o + 5), element(a, o + 6));
    } else {
      p.quaternion_xyzw = Eigen::Vector4d(element(a, o + 4), element(a, o + 5), element(a, o + 6), element(a, o + 3));
    }
    p.openness = element(a, o + 7);
  }
  return poses;
}

Result<robot::JointVector> parse_joint_text(std::string_view text, const std::string& name) {
  robot::JointVector q{};
  int n = 0;
  size_t i = 0;
  while (i < text.size()) {
    const char c = text[i];
    if (c == '#') {
      while (i < text.size() && text[i] != '\n') ++i;
      continue;
    }
    if (c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == ',') {
      ++i;
      continue;
    }
    size_t end = i;
    while (end < text.size() && text[end] != ' ' && text[end] != '\t' && text[end] != '\n' && text[end] != '\r' &&
           text[end] != ',' && text[end] != '#') {
      ++end;
    }
    const std::string token(text.substr(i, end - i));
    char* parsed_end = nullptr;
    errno = 0;
    const double v = std::strtod(token.c_str(), &parsed_end);
    if (parsed_end != token.c_str() + token.size() || token.empty()) {
      return Status::error("joint state '" + name + "': '" + token + "' is not a number");
    }
    if (n == robot::kArmDof) {
      return Status::error("joint state '" + name + "': expected 7 joint angles, got more");
    }
    q[n++] = v;
    i = end;
  }
  if (n != robot::kArmDof) {
    return Status::error("joint state '" + name + "': expected 7 joint angles, got " + std::to_string(n));
  }
  return q;
}

Result<std::vector<Eigen::Vector3d>> cloud_from_npy(const NpyArray& a, const std::string& name) {
  const std::vector<int64_t>& s = a.shape;
  if (!is_float(a.dtype)) return Status::error("cloud '" + name + "': expected float32 or float64, got " + npy_dtype_descr(a.dtype));
  const bool ok = (s.size() == 2 && s[1] == 3) || (s.size() == 3 && s[2] == 3);
  if (!ok || a.num_elements() == 0) {
    return Status::error("cloud '" + name + "': expected shape (N, 3), (1, N, 3) or (H, W, 3) with N > 0, got " +
                         a.shape_string());
  }
  const int64_t n = a.num_elements() / 3;
  std::vector<Eigen::Vector3d> points(static_cast<size_t>(n));
  for (int64_t i = 0; i < n; ++i) {
    points[static_cast<size_t>(i)] = Eigen::Vector3d(element(a, 3 * i), element(a, 3 * i + 1), element(a, 3 * i + 2));
  }
  return points;
}

}  // namespace i2a::safety
