#include "goal/camera.h"

#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

namespace i2a::goal {

std::optional<Eigen::Vector2i> Intrinsics::project(const Eigen::Vector3d& p, int width, int height) const {
  if (!(p.z() > 0.0)) return std::nullopt;
  const double uf = std::nearbyint(p.x() * fx / p.z() + cx);
  const double vf = std::nearbyint(p.y() * fy / p.z() + cy);
  if (!(uf >= 0.0 && uf < width && vf >= 0.0 && vf < height)) return std::nullopt;
  return Eigen::Vector2i(static_cast<int>(uf), static_cast<int>(vf));
}

Result<Intrinsics> parse_intrinsics(std::string_view text) {
  std::vector<double> v;
  std::string s(text);
  const char* p = s.c_str();
  while (*p != '\0') {
    char* end = nullptr;
    const double x = std::strtod(p, &end);
    if (end == p || !std::isfinite(x)) break;
    v.push_back(x);
    p = end;
    if (*p == ',') ++p;
    else if (*p != '\0') break;
  }
  if (*p != '\0' || v.size() != 4) {
    return Status::error("intrinsics '" + s + "': expected four finite numbers fx,fy,cx,cy");
  }
  if (v[0] == 0.0 || v[1] == 0.0) return Status::error("intrinsics '" + s + "': fx and fy must be non-zero");
  return Intrinsics{v[0], v[1], v[2], v[3]};
}

Intrinsics rlbench_front_intrinsics(int width) {
  const double half = 0.5 * width;
  // 20 * (pi / 180), the way Python's math.radians rounds it.
  const double f = -half / std::tan(20.0 * (M_PI / 180.0));
  return {f, f, half, half};
}

}  // namespace i2a::goal
