// i2a register: correspondence-free rigid registration of two PLY clouds
// (goal/registration.h).
//
// usage: i2a register --source A.ply --target B.ply --out T.txt [--json R.json]
//                     [--inlier-distance M] [--min-fitness F] [--threads N]
// Writes the 4x4 source -> target transform (origin convention) to T.txt,
// prints the verdict and figures, and with --json the verdict, its reasons,
// the figures and the alternative poses. Exit codes:
//   0  confident (unique, and as tight a fit as the overlap allows);
//   4  ambiguous or doubtful: T.txt (and R.json) still hold the best
//      estimate, one stderr line says why and lists the alternatives;
//   1  nothing fits, or an input is bad (nothing is written);
//   2  usage.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "goal/file_io.h"
#include "goal/matrix_text.h"
#include "goal/ply_io.h"
#include "goal/json_writer.h"
#include "goal/registration.h"
#include "goal/registration_report.h"
#include "tools/i2a/commands.h"

namespace i2a::cli {
namespace {

constexpr const char* kUsage =
    "usage: i2a register --source A.ply --target B.ply --out T.txt [--json R.json] [--inlier-distance M] [--min-fitness F] [--threads N]\n"
    "exit: 0 confident, 4 ambiguous or doubtful (best estimate written), 1 nothing fits or bad input, 2 usage\n";

int usage_error(const std::string& msg) {
  std::fprintf(stderr, "i2a register: %s\n%s", msg.c_str(), kUsage);
  return 2;
}

}  // namespace

int register_main(int argc, char** argv) {
  std::string source, target, out, json;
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
    else if (a == "--json") json = v;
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
  const goal::RegistrationResult& res = r.value();
  // Outputs as staged files: T.txt (and R.json) appear complete or not at all.
  const auto stage = [](const std::string& path, const std::string& text) -> Status {
    const size_t slash = path.find_last_of('/');
    goal::StagedOutputs staged(slash == std::string::npos ? "." : path.substr(0, slash));
    I2A_RETURN_IF_ERROR(staged.stage(slash == std::string::npos ? path : path.substr(slash + 1), text));
    return staged.commit();
  };
  if (Status st = stage(out, goal::format_matrix4(res.transform.matrix())); !st.is_ok()) {
    std::fprintf(stderr, "i2a register: %s\n", st.message().c_str());
    return 1;
  }
  if (!json.empty()) {
    goal::JsonWriter j;
    j.begin_object();
    j.key("source").value(source);
    j.key("target").value(target);
    j.key("inlier_distance_m").value(options.inlier_distance);
    j.key("convention").value("source -> target, origin convention: x' = R x + t");
    j.key("matrix").begin_array();
    const Eigen::Matrix4d m = res.transform.matrix();
    for (int row = 0; row < 4; ++row) {
      const double v[4] = {m(row, 0), m(row, 1), m(row, 2), m(row, 3)};
      j.numbers(v, 4);
    }
    j.end_array();
    j.key("registration");
    goal::write_registration_verdict(j, res);
    j.end_object();
    if (Status st = stage(json, j.str() + "\n"); !st.is_ok()) {
      std::fprintf(stderr, "i2a register: %s\n", st.message().c_str());
      return 1;
    }
  }
  std::printf("%s: source fitness %.4f, target fitness %.4f, tightness %.3f, rmse %.6f, overlap %.4f (inlier distance %.4g, %d hypotheses)\n",
              goal::verdict_name(res.verdict), res.fitness, res.reverse_fitness, res.tightness, res.rmse, res.overlap, options.inlier_distance,
              res.hypotheses);
  if (res.verdict != goal::RegistrationVerdict::kConfident) {
    std::fprintf(stderr, "i2a register: %s (best estimate written to %s)\n", goal::registration_verdict_line(res).c_str(), out.c_str());
    return 4;
  }
  return 0;
}

}  // namespace i2a::cli
