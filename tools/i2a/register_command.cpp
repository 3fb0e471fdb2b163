// i2a register: correspondence-free rigid registration of two PLY clouds
// (goal/registration.h).
//
// usage: i2a register --source A.ply --target B.ply --out T.txt
//                     [--inlier-distance M] [--min-fitness F] [--threads N]
// Writes the 4x4 source -> target transform (origin convention) to T.txt and
// prints fitness (inlier fraction), RMSE and overlap. Exit 1 with the best
// figures when no hypothesis fits; nothing is written then.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "goal/file_io.h"
#include "goal/matrix_text.h"
#include "goal/ply_io.h"
#include "goal/registration.h"
#include "tools/i2a/commands.h"

namespace i2a::cli {
namespace {

constexpr const char* kUsage =
    "usage: i2a register --source A.ply --target B.ply --out T.txt [--inlier-distance M] [--min-fitness F] [--threads N]\n";

int usage_error(const std::string& msg) {
  std::fprintf(stderr, "i2a register: %s\n%s", msg.c_str(), kUsage);
  return 2;
}

}  // namespace

int register_main(int argc, char** argv) {
  std::string source, target, out;
  goal::RegistrationOptions options;
  options.threads = 2;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    }
    if (i + 1 >= argc) return usage_error("missing value after " + a);
    const std::string v = argv[++i];
    char* end = nullptr;
    if (a == "--source") source = v;
    else if (a == "--target") target = v;
    else if (a == "--out") out = v;
    else if (a == "--inlier-distance") {
      options.inlier_distance = std::strtod(v.c_str(), &end);
      if (end != v.c_str() + v.size() || !(options.inlier_distance > 0.0) || !std::isfinite(options.inlier_distance)) return usage_error("--inlier-distance: expected a positive number");
    } else if (a == "--min-fitness") {
      options.min_fitness = std::strtod(v.c_str(), &end);
      if (end != v.c_str() + v.size() || !(options.min_fitness >= 0.0 && options.min_fitness <= 1.0)) return usage_error("--min-fitness: expected a number in [0, 1]");
    } else if (a == "--threads") {
      const long t = std::strtol(v.c_str(), &end, 10);
      if (end != v.c_str() + v.size() || t < 1 || t > 64) return usage_error("--threads: expected 1..64");
      options.threads = static_cast<int>(t);
    } else {
      return usage_error("unknown argument '" + a + "'");
    }
  }
  if (source.empty() || target.empty() || out.empty()) return usage_error("--source, --target and --out are required");
  Result<goal::PointCloud> s = goal::read_ply(source);
  if (!s.is_ok()) {
    std::fprintf(stderr, "i2a register: %s\n", s.status().message().c_str());
    return 1;
  }
  Result<goal::PointCloud> t = goal::read_ply(target);
  if (!t.is_ok()) {
    std::fprintf(stderr, "i2a register: %s\n", t.status().message().c_str());
    return 1;
  }
  Result<goal::RegistrationResult> r = goal::register_clouds(s.value().points, t.value().points, options);
  if (!r.is_ok()) {
    std::fprintf(stderr, "i2a register: %s\n", r.status().message().c_str());
    return 1;
  }
  // Output as a staged file: T.txt appears complete or not at all.
  const size_t slash = out.find_last_of('/');
  goal::StagedOutputs staged(slash == std::string::npos ? "." : out.substr(0, slash));
  const std::string name = slash == std::string::npos ? out : out.substr(slash + 1);
  if (Status st = staged.stage(name, goal::format_matrix4(r.value().transform.matrix())); !st.is_ok() || !(st = staged.commit()).is_ok()) {
    std::fprintf(stderr, "i2a register: %s\n", st.message().c_str());
    return 1;
  }
  std::printf("fitness %.4f rmse %.6f overlap %.4f (inlier distance %.4g, %d hypotheses)\n", r.value().fitness, r.value().rmse, r.value().overlap,
              options.inlier_distance, r.value().hypotheses);
  return 0;
}

}  // namespace i2a::cli
