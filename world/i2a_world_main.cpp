// i2a-world: generated tabletop scenes and the scripted expert's
// demonstrations (docs/world.md).
//
// usage: i2a-world demos --out DIR [--episodes N] [--seed S] [--first I] [--size N]
//                        [--goal-view N] [--known-t-obj] [--pose-noise M] [--yaw-noise R]
//                        [--colour-jitter N] [--missing F] [--threads N]
//        i2a-world scene --out DIR [--seed S] [--index I] [--size N]
// demos writes DIR/dataset.json, DIR/instructions.npy, DIR/episodes/NNNNNN/.
// scene writes one scene's initial view (front_rgb.png), the imagined goal's
// inputs for `i2a goal` and goal_command.txt. Exit 0, 1 on failure, 2 on bad usage.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <set>
#include <string>

#include <opencv2/imgcodecs.hpp>

#include "robot/franka_model.h"
#include "world/demonstrations.h"

namespace {

using namespace i2a::world;

constexpr const char* kUsage =
    "usage: i2a-world demos --out DIR [--episodes N] [--seed S] [--first I] [--size N] [--goal-view N] [--known-t-obj]\n"
    "                       [--pose-noise M] [--yaw-noise R] [--colour-jitter N] [--missing F] [--threads N]\n"
    "       i2a-world scene --out DIR [--seed S] [--index I] [--size N]\n";

int usage_error(const std::string& msg) {
  std::fprintf(stderr, "i2a-world: %s\n%s", msg.c_str(), kUsage);
  return 2;
}

bool parse_u64(const std::string& s, uint64_t lo, uint64_t hi, uint64_t* v) {
  if (s.empty() || s[0] == '-') return false;
  char* end = nullptr;
  const unsigned long long x = std::strtoull(s.c_str(), &end, 10);
  if (end != s.c_str() + s.size() || x < lo || x > hi) return false;
  *v = x;
  return true;
}

bool parse_double(const std::string& s, double lo, double hi, double* v) {
  char* end = nullptr;
  *v = std::strtod(s.c_str(), &end);
  return !s.empty() && end == s.c_str() + s.size() && std::isfinite(*v) && *v >= lo && *v <= hi;
}

int run_demos(std::map<std::string, std::string>& opt, bool known) {
  DemonstrationOptions o;
  uint64_t v = 0;
  double d = 0.0;
  if (!opt.count("--out")) return usage_error("demos needs --out DIR");
  if (opt.count("--episodes")) {
    if (!parse_u64(opt["--episodes"], 1, 100000, &v)) return usage_error("--episodes: expected 1..100000");
    o.episodes = static_cast<int>(v);
  }
  if (opt.count("--seed") && !parse_u64(opt["--seed"], 0, UINT64_MAX, &o.seed)) return usage_error("--seed: expected a non-negative integer");
  if (opt.count("--first") && !parse_u64(opt["--first"], 0, UINT64_MAX / 2, &o.first_index)) return usage_error("--first: expected a non-negative integer");
  if (opt.count("--size")) {
    if (!parse_u64(opt["--size"], 8, 1024, &v)) return usage_error("--size: expected 8..1024");
    o.image_size = static_cast<int>(v);
  }
  if (opt.count("--goal-view")) {
    if (!parse_u64(opt["--goal-view"], 64, 2048, &v)) return usage_error("--goal-view: expected 64..2048");
    o.goal_view_size = static_cast<int>(v);
  }
  if (opt.count("--threads")) {
    if (!parse_u64(opt["--threads"], 1, 64, &v)) return usage_error("--threads: expected 1..64");
    o.goal.threads = static_cast<int>(v);
  }
  if (opt.count("--pose-noise")) {
    if (!parse_double(opt["--pose-noise"], 0.0, 0.1, &d)) return usage_error("--pose-noise: expected metres in [0, 0.1]");
    o.goal.position_noise = d;
  }
  if (opt.count("--yaw-noise")) {
    if (!parse_double(opt["--yaw-noise"], 0.0, 1.0, &d)) return usage_error("--yaw-noise: expected radians in [0, 1]");
    o.goal.yaw_noise = d;
  }
  if (opt.count("--colour-jitter")) {
    if (!parse_u64(opt["--colour-jitter"], 0, 255, &v)) return usage_error("--colour-jitter: expected 0..255");
    o.goal.colour_jitter = static_cast<int>(v);
  }
  if (opt.count("--missing")) {
    if (!parse_double(opt["--missing"], 0.0, 0.9, &d)) return usage_error("--missing: expected a fraction in [0, 0.9]");
    o.goal.missing = d;
  }
  o.goal.seed = o.seed;
  o.known_t_obj = known;
  const auto t0 = std::chrono::steady_clock::now();
  int written = 0;
  const i2a::Status st = write_demonstrations(opt["--out"], o, [&](int i, const EpisodeSummary& s) {
    written += s.written ? 1 : 0;
    std::printf("[%d/%d] episode %llu %-7s %s %.2f s%s%s\n", i + 1, o.episodes, static_cast<unsigned long long>(s.index), family_name(s.family),
                s.written ? "ok    " : "FAILED", s.seconds, s.error.empty() ? "" : ": ", s.error.c_str());
    std::fflush(stdout);
  });
  if (!st.is_ok()) {
    std::fprintf(stderr, "i2a-world: %s\n", st.message().c_str());
    return 1;
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("written: %d/%d episodes in %.1f s (%.3f s per episode) to %s\n", written, o.episodes, seconds, seconds / o.episodes,
              opt["--out"].c_str());
  return written == o.episodes ? 0 : 1;
}

int run_scene(std::map<std::string, std::string>& opt) {
  if (!opt.count("--out")) return usage_error("scene needs --out DIR");
  uint64_t seed = 0, index = 0, size = 256;
  if (opt.count("--seed") && !parse_u64(opt["--seed"], 0, UINT64_MAX, &seed)) return usage_error("--seed: expected a non-negative integer");
  if (opt.count("--index") && !parse_u64(opt["--index"], 0, UINT64_MAX / 2, &index)) return usage_error("--index: expected a non-negative integer");
  if (opt.count("--size") && !parse_u64(opt["--size"], 64, 2048, &size)) return usage_error("--size: expected 64..2048");
  i2a::Result<Scene> scene = generate_scene(seed, index);
  if (!scene.is_ok()) {
    std::fprintf(stderr, "i2a-world: %s\n", scene.status().message().c_str());
    return 1;
  }
  i2a::Result<Renderer> renderer = Renderer::create(static_cast<int>(size));
  i2a::Result<WorldSim> world = WorldSim::create(scene.value(), i2a::robot::kReadyPose, i2a::robot::kMaxGripperOpening);
  if (!renderer.is_ok() || !world.is_ok()) {
    std::fprintf(stderr, "i2a-world: %s%s\n", renderer.status().message().c_str(), world.status().message().c_str());
    return 1;
  }
  RenderedView view = renderer.value().make_view();
  const RobotDrawing robot = world.value().drawing();
  renderer.value().render(scene.value(), &robot, &view);
  ImaginedGoalOptions go;
  i2a::Result<ImaginedGoal> g = make_imagined_goal(scene.value(), view, renderer.value(), go);
  if (!g.is_ok()) {
    std::fprintf(stderr, "i2a-world: %s\n", g.status().message().c_str());
    return 1;
  }
  const std::string dir = opt["--out"];
  i2a::Status st = write_goal_inputs(dir, g.value(), go);
  cv::Mat front(view.size, view.size, CV_8UC3);
  for (int i = 0; i < view.size * view.size; ++i) {
    for (int k = 0; k < 3; ++k) front.data[3 * i + k] = view.rgb[3 * i + 2 - k];
  }
  if (st.is_ok() && !cv::imwrite(dir + "/front_rgb.png", front)) st = i2a::Status::error("cannot write '" + dir + "/front_rgb.png'");
  if (!st.is_ok()) {
    std::fprintf(stderr, "i2a-world: %s\n", st.message().c_str());
    return 1;
  }
  std::printf("scene %llu of seed %llu (%s): %s\nrun from %s: %s\n", static_cast<unsigned long long>(index), static_cast<unsigned long long>(seed),
              family_name(scene.value().task.family), instruction_text(scene.value()).c_str(), dir.c_str(),
              goal_command_line(g.value(), go, "goal").c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) return usage_error("missing command (demos or scene)");
  const std::string cmd = argv[1];
  if (cmd == "--help" || cmd == "-h") {
    std::fputs(kUsage, stdout);
    return 0;
  }
  if (cmd != "demos" && cmd != "scene") return usage_error("unknown command '" + cmd + "'");
  static const std::set<std::string> kValued = {"--out", "--episodes", "--seed", "--first", "--size", "--goal-view", "--pose-noise", "--yaw-noise",
                                                "--colour-jitter", "--missing", "--threads", "--index"};
  std::map<std::string, std::string> opt;
  bool known = false;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--known-t-obj" && cmd == "demos") {
      known = true;
      continue;
    }
    if (!kValued.count(a)) return usage_error("unknown argument '" + a + "'");
    if (i + 1 >= argc) return usage_error("missing value after " + a);
    if (opt.count(a)) return usage_error(a + " given twice");
    opt[a] = argv[++i];
  }
  return cmd == "demos" ? run_demos(opt, known) : run_scene(opt);
}
