// i2a demo [--out DIR] [--episodes N] [--scene generated|rlbench] [--policy P | --oracle]
//          [--seed S] [--first-index I] [--noise-seed S] [--threads 1|2] [--rt enforce|try|off]
//          [--time-scale X] [--lockstep] [--keyposes K] [--margin M]
//
// The task end to end on the simulated Franka (demo/episode.h): per
// episode a generated scene (held-out seed 1000 by default), its imagined
// goal and T_obj through the goal stage, the policy in the C++ runtime,
// every chunk collision-checked, the 1 kHz loop on the simulator. Prints a
// line per episode and the summary (its last line `success: K/N`); writes
// DIR/report.json, the PNG plots and images, and one flight-recorder log
// per episode in DIR/episodes/ (i2a replay re-runs it bit for bit).
// Exit 0 when every episode ran (whatever their outcome), 1 on an error,
// 2 on bad usage.
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>

#include "control/realtime_setup.h"
#include "demo/episode.h"
#include "demo/flight_log.h"
#include "demo/policy.h"
#include "demo/report.h"
#include "tools/i2a/commands.h"

namespace i2a::cli {
namespace {

int usage(const std::string& problem) {
  if (!problem.empty()) std::fprintf(stderr, "i2a demo: %s\n", problem.c_str());
  std::fprintf(stderr,
               "usage: i2a demo [--out DIR] [--episodes N] [--scene generated|rlbench] [--policy P | --oracle] [--seed S]\n"
               "                [--first-index I] [--noise-seed S] [--threads 1|2] [--rt enforce|try|off] [--time-scale X] [--lockstep] [--keyposes K] [--margin M]\n");
  return 2;
}

bool parse_u64(const char* s, uint64_t* out) {
  if (s == nullptr || *s == '\0' || *s == '-') return false;
  char* end = nullptr;
  *out = std::strtoull(s, &end, 10);
  return *end == '\0';
}

}  // namespace

int demo_main(int argc, char** argv) {
  std::string out = "demo-report", scene = "generated", policy_path = "fixtures/demo_policy/policy.i2a";
  uint64_t episodes = 3, seed = 1000, first = 0, noise_seed = 1;
  int threads = 2;
  bool oracle = false, lockstep = false;
  int keyposes = demo::EpisodeOptions{}.max_keyposes;
  double time_scale = 1.0, margin = demo::EpisodeOptions{}.margin;
  control::RtMode rt = control::RtMode::kTry;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const char* v = i + 1 < argc ? argv[i + 1] : nullptr;
    const auto need = [&](const char* what) -> bool {
      if (v == nullptr) return false;
      (void)what;
      ++i;
      return true;
    };
    if (a == "--out") {
      if (!need("DIR")) return usage("--out needs a folder");
      out = v;
    } else if (a == "--episodes") {
      if (!need("N") || !parse_u64(v, &episodes) || episodes < 1 || episodes > 100000) return usage("--episodes: expected 1..100000");
    } else if (a == "--scene") {
      if (!need("KIND")) return usage("--scene needs generated or rlbench");
      scene = v;
      if (scene != "generated" && scene != "rlbench") return usage("--scene: expected generated or rlbench, got '" + scene + "'");
    } else if (a == "--policy") {
      if (!need("P")) return usage("--policy needs a policy file");
      policy_path = v;
    } else if (a == "--oracle") {
      oracle = true;
    } else if (a == "--keyposes") {
      uint64_t k = 0;
      if (!need("K") || !parse_u64(v, &k) || k < 1 || k > 64) return usage("--keyposes: expected 1..64");
      keyposes = static_cast<int>(k);
    } else if (a == "--lockstep") {
      lockstep = true;
    } else if (a == "--seed") {
      if (!need("S") || !parse_u64(v, &seed)) return usage("--seed: expected a non-negative integer");
    } else if (a == "--first-index") {
      if (!need("I") || !parse_u64(v, &first)) return usage("--first-index: expected a non-negative integer");
    } else if (a == "--noise-seed") {
      if (!need("S") || !parse_u64(v, &noise_seed)) return usage("--noise-seed: expected a non-negative integer");
    } else if (a == "--threads") {
      if (!need("T")) return usage("--threads needs 1 or 2");
      threads = std::atoi(v);
      if (threads != 1 && threads != 2) return usage("--threads: expected 1 or 2");
    } else if (a == "--rt") {
      if (!need("MODE")) return usage("--rt needs enforce, try or off");
      const Status st = control::parse_rt_mode(v, &rt);
      if (!st.is_ok()) return usage(st.message());
    } else if (a == "--time-scale") {
      char* end = nullptr;
      if (!need("X")) return usage("--time-scale needs a factor");
      time_scale = std::strtod(v, &end);
      if (*end != '\0' || !(time_scale >= 1.0 && time_scale <= 20.0)) return usage("--time-scale: expected 1..20 (robot seconds per wall second)");
    } else if (a == "--margin") {
      char* end = nullptr;
      if (!need("M")) return usage("--margin needs metres");
      margin = std::strtod(v, &end);
      if (*end != '\0' || !(margin >= 0.001 && margin <= 0.2)) return usage("--margin: expected 0.001..0.2 m");
    } else {
      return usage("unknown argument '" + a + "'");
    }
  }
  if (scene == "rlbench") {
    std::fprintf(stderr, "i2a demo: --scene rlbench is not implemented yet (the RLBench scenes have no arm state or object poses to simulate; docs/demo.md)\n");
    return 1;
  }
  std::unique_ptr<demo::EnginePolicy> policy;
  if (!oracle) {
    if (!std::filesystem::exists(policy_path)) {
      std::fprintf(stderr, "i2a demo: no policy file '%s' (pass --policy FILE, or --oracle for the scripted expert's keyposes)\n", policy_path.c_str());
      return 1;
    }
    Result<std::unique_ptr<demo::EnginePolicy>> p = demo::EnginePolicy::load(policy_path, threads);
    if (!p.is_ok()) {
      std::fprintf(stderr, "i2a demo: %s\n", p.status().message().c_str());
      return 1;
    }
    policy = std::move(p.value());
  }
  const int size = policy != nullptr ? policy->shape().image_size : 128;
  Result<world::Renderer> policy_view = world::Renderer::create(size);
  Result<world::Renderer> goal_view = world::Renderer::create(256);
  if (!policy_view.is_ok() || !goal_view.is_ok()) {
    std::fprintf(stderr, "i2a demo: %s\n", (!policy_view.is_ok() ? policy_view.status() : goal_view.status()).message().c_str());
    return 1;
  }
  std::error_code ec;
  std::filesystem::create_directories(out + "/episodes", ec);
  if (ec) {
    std::fprintf(stderr, "i2a demo: cannot create '%s/episodes': %s\n", out.c_str(), ec.message().c_str());
    return 1;
  }
  demo::DemoReport report;
  report.policy = oracle ? "scripted expert (oracle)" : policy_path;
  report.policy_kind = oracle ? "oracle" : "engine";
  report.seed = seed;
  report.threads = threads;
  std::printf("i2a demo: %llu episode(s) of generated scenes, seed %llu from index %llu, policy %s, robot time x%.1f\n",
              static_cast<unsigned long long>(episodes), static_cast<unsigned long long>(seed), static_cast<unsigned long long>(first),
              report.policy.c_str(), time_scale);
  std::fflush(stdout);
  for (uint64_t e = 0; e < episodes; ++e) {
    demo::EpisodeOptions o;
    o.scene_seed = seed;
    o.scene_index = first + e;
    o.noise_seed = noise_seed;
    o.oracle = oracle;
    o.rt = rt;
    o.lockstep = lockstep;
    o.max_keyposes = keyposes;
    o.margin = margin;
    o.period_ns = static_cast<int64_t>(1e6 / time_scale);
    if (time_scale > 1.0) o.max_missed_ticks = 1 << 30;  // faster than real time: the FCI's 20-tick rule does not apply
    char stem[32];
    std::snprintf(stem, sizeof(stem), "%06llu", static_cast<unsigned long long>(o.scene_index));
    Result<demo::EpisodeResult> r = demo::run_episode(policy.get(), o, policy_view.value(), goal_view.value());
    if (!r.is_ok()) {
      std::printf("  episode %llu/%llu (scene %s): error: %s\n", static_cast<unsigned long long>(e + 1), static_cast<unsigned long long>(episodes), stem,
                  r.status().message().c_str());
      demo::EpisodeLine l;
      l.index = o.scene_index;
      l.outcome = "error: " + r.status().message();
      report.episodes.push_back(l);
      continue;
    }
    demo::EpisodeResult& ep = r.value();
    const std::string log_path = out + "/episodes/" + stem + ".i2alog";
    const Status written = demo::write_flight_log(log_path, ep.log);
    if (!written.is_ok()) {
      std::fprintf(stderr, "i2a demo: %s\n", written.message().c_str());
      return 1;
    }
    const Status images = demo::write_episode_images(out + "/episodes", stem, ep);
    if (!images.is_ok()) {
      std::fprintf(stderr, "i2a demo: %s\n", images.message().c_str());
      return 1;
    }
    demo::add_episode(&report, ep, log_path);
    std::printf("  episode %llu/%llu (scene %s, %s): %s, object %.1f mm / %.1f deg off, %d chunk(s) accepted, %d rejected, %.1f s\n",
                static_cast<unsigned long long>(e + 1), static_cast<unsigned long long>(episodes), stem, world::family_name(ep.family),
                ep.outcome.c_str(), ep.final_error.position * 1000.0, ep.final_error.angle * 180.0 / 3.14159265358979323846,
                ep.chunks_accepted, ep.chunks_rejected, ep.seconds);
    std::fflush(stdout);
  }
  Status st = demo::write_summary_plots(out, report);
  if (st.is_ok()) st = demo::write_report_json(out + "/report.json", report);
  if (!st.is_ok()) {
    std::fprintf(stderr, "i2a demo: %s\n", st.message().c_str());
    return 1;
  }
  std::printf("report: %s/report.json, plots and images in %s, flight logs in %s/episodes/\n", out.c_str(), out.c_str(), out.c_str());
  std::printf("%s", demo::summary_text(report).c_str());
  return 0;
}

}  // namespace i2a::cli
