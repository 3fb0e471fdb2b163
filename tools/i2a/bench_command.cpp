// i2a bench [--policy POLICY | --config paper|small] [--inputs DIR] [--threads 1|2]
//           [--runs N] [--json FILE] [--sampler ddpm|ddim:N] [--precision fp32|bf16|bf16-avx512]
//
// Per-stage inference timing on the machine at hand: load (open + prepare),
// backbone + FPN per camera image, the rest of the encoder, one denoising
// step and the full inference (steady state: the goal camera cached as the
// engine does per episode; the first, uncached inference is reported
// separately), each as median / p99 / max over the runs, with its useful
// FLOPs (runtime/flop_count.h), GFLOP/s and share of the FMA peak measured
// at start and at the end of the same run for the ISA in use on as many
// cores as threads (kernels/peak/fma_peak.h; the higher of the two is used,
// since other processes share the cores). Without --policy a paper-size
// policy with seeded synthetic weights is written to a temporary file;
// without --inputs (a directory as for `i2a infer`, B = 1) the inputs are
// seeded synthetic ones.
// `--steps N` is accepted as a synonym of --runs N.
// With an opt-in faster mode (--sampler ddim:N, --precision bf16;
// docs/runtime.md §10) the
// stages are timed in that mode, and a second engine with the default
// options (the trained 100-step fp32 DDPM) runs alternately with it on the
// same inputs and seed: the report gives the mode's measured deviation from
// that result (max |delta| of position in metres, rotation in radians,
// openness), for scale the default's own spread between seeds 1 and 2, and
// both full-inference and denoising-step times (wall and process CPU time).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "kernels/dispatch.h"
#include "kernels/peak/fma_peak.h"
#include "model_format/policy_writer.h"
#include "model_format/synthetic_policy.h"
#include "runtime/engine_modes.h"
#include "runtime/flop_count.h"
#include "runtime/input_files.h"
#include "runtime/policy_engine.h"
#include "tools/i2a/commands.h"

namespace i2a::cli {
namespace {

using Clock = std::chrono::steady_clock;

int usage() {
  std::fprintf(stderr,
               "usage: i2a bench [--policy POLICY | --config paper|small] [--inputs DIR] [--threads 1|2] "
               "[--runs N] [--json FILE] [--sampler ddpm|ddim:N] [--precision fp32|bf16|bf16-avx512]\n");
  return 2;
}

double ms_since(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

// Process CPU time (all threads): on a shared machine the wall clock also
// counts other processes' time slices.
double cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

// Max |delta| between two (L, 8) outputs [xyz, quaternion, openness]:
// position (m), rotation (rad, the angle between the two orientations,
// q and -q alike) and openness.
struct Deviation {
  double position_m = 0, rotation_rad = 0, openness = 0;
};

Deviation deviation_of(const std::vector<float>& a, const std::vector<float>& b) {
  Deviation d;
  for (size_t r = 0; r + 8 <= a.size(); r += 8) {
    for (size_t i = 0; i < 3; ++i)
      d.position_m = std::max(d.position_m, std::fabs(static_cast<double>(a[r + i]) - static_cast<double>(b[r + i])));
    double dot = 0, na = 0, nb = 0;
    for (size_t i = 3; i < 7; ++i) {
      dot += static_cast<double>(a[r + i]) * static_cast<double>(b[r + i]);
      na += static_cast<double>(a[r + i]) * static_cast<double>(a[r + i]);
      nb += static_cast<double>(b[r + i]) * static_cast<double>(b[r + i]);
    }
    const double c = std::min(1.0, std::fabs(dot) / std::sqrt(na * nb));
    d.rotation_rad = std::max(d.rotation_rad, 2.0 * std::acos(c));
    d.openness = std::max(d.openness, std::fabs(static_cast<double>(a[r + 7]) - static_cast<double>(b[r + 7])));
  }
  return d;
}

struct Stat {
  double median = 0, p99 = 0, max = 0;
  size_t samples = 0;
};

Stat stat_of(std::vector<double> v) {
  Stat s;
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  const auto at = [&](double p) {
    return v[std::min(v.size() - 1, static_cast<size_t>(p * static_cast<double>(v.size() - 1) + 0.5))];
  };
  s.median = at(0.5);
  s.p99 = at(0.99);
  s.max = v.back();
  s.samples = v.size();
  return s;
}

// GFLOP/s of the ISA's FMA loop on `threads` cores at once.
double measure_peak(kernels::Isa isa, int threads) {
  const int64_t iters = 4'000'000;
  double best = 0;
  for (int rep = 0; rep < 3; ++rep) {
    std::vector<float> sink(static_cast<size_t>(threads), 0.0f);
    const Clock::time_point t0 = Clock::now();
    std::vector<std::thread> workers;
    for (int i = 1; i < threads; ++i)
      workers.emplace_back([&, i] { sink[static_cast<size_t>(i)] = kernels::fma_peak_loop(isa, iters, 1.0f); });
    sink[0] = kernels::fma_peak_loop(isa, iters, 1.0f);
    for (auto& w : workers) w.join();
    const double sec = std::chrono::duration<double>(Clock::now() - t0).count();
    volatile float keep = sink[0];
    (void)keep;
    best = std::max(best, static_cast<double>(iters * kernels::fma_peak_flops_per_iteration(isa) * threads) / sec * 1e-9);
  }
  return best;
}

struct Inputs {
  std::vector<float> rgb, pcd, instruction, gripper, gt;
  runtime::PolicyInputs in;
};

Inputs make_inputs(const model_format::PolicyConfig& c) {
  Inputs x;
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  const int64_t H = c.image_height, W = c.image_width, nc = c.num_cameras;
  const int64_t n = nc * 3 * H * W;
  x.rgb.resize(static_cast<size_t>(n));
  x.pcd.resize(static_cast<size_t>(n));
  for (auto& v : x.rgb) v = u(rng);
  for (size_t i = 0; i < x.pcd.size(); ++i) {
    const size_t axis = (i / static_cast<size_t>(H * W)) % 3;
    x.pcd[i] = static_cast<float>(c.bounds_min[axis] +
                                  (c.bounds_max[axis] - c.bounds_min[axis]) * static_cast<double>(u(rng)));
  }
  x.instruction.resize(static_cast<size_t>(c.instruction_tokens * c.instruction_dim));
  for (auto& v : x.instruction) v = u(rng) - 0.5f;
  x.gripper.resize(static_cast<size_t>(c.nhist * 8));
  for (uint32_t r = 0; r < c.nhist; ++r) {
    float* g = x.gripper.data() + r * 8;
    for (size_t a = 0; a < 3; ++a) g[a] = static_cast<float>(0.5 * (c.bounds_min[a] + c.bounds_max[a]));
    g[3] = 0, g[4] = 0, g[5] = 0, g[6] = 1, g[7] = 1;
  }
  x.gt.assign(16, 0.0f);
  for (int i = 0; i < 4; ++i) x.gt[static_cast<size_t>(i * 5)] = 1.0f;
  x.in.rgb = runtime::TensorSpan::of(x.rgb, {1, nc, 3, H, W});
  x.in.pcd = runtime::TensorSpan::of(x.pcd, {1, nc, 3, H, W});
  if (c.use_instruction)
    x.in.instruction =
        runtime::TensorSpan::of(x.instruction, {1, int64_t{c.instruction_tokens}, int64_t{c.instruction_dim}});
  x.in.curr_gripper = runtime::TensorSpan::of(x.gripper, {1, int64_t{c.nhist}, 8});
  if (c.has_transformation_token()) x.in.gt_matrix = runtime::TensorSpan::of(x.gt, {1, 4, 4});
  x.in.traj_len = 1;
  return x;
}

struct StageResult {
  const char* name;
  Stat time;
  double flops;  // useful FLOPs of one sample (0: not a compute stage)
};

int fail(const std::string& msg) {
  std::fprintf(stderr, "i2a bench: %s\n", msg.c_str());
  return 1;
}

}  // namespace

int bench_main(int argc, char** argv) {
  std::string policy, config = "paper", json, inputs_dir;
  int threads = 2, runs = 3;
  runtime::EngineOptions options;
  for (int i = 1; i < argc; ++i) {
    const bool has_value = i + 1 < argc;
    if (std::strcmp(argv[i], "--policy") == 0 && has_value) {
      policy = argv[++i];
    } else if (std::strcmp(argv[i], "--config") == 0 && has_value) {
      config = argv[++i];
      if (config != "paper" && config != "small") return usage();
    } else if (std::strcmp(argv[i], "--threads") == 0 && has_value) {
      threads = std::atoi(argv[++i]);
    } else if ((std::strcmp(argv[i], "--runs") == 0 || std::strcmp(argv[i], "--steps") == 0) && has_value) {
      runs = std::atoi(argv[++i]);
    } else if (std::strcmp(argv[i], "--inputs") == 0 && has_value) {
      inputs_dir = argv[++i];
    } else if (std::strcmp(argv[i], "--sampler") == 0 && has_value) {
      if (Status st = runtime::parse_sampler_mode(argv[++i], &options); !st.is_ok()) {
        std::fprintf(stderr, "i2a bench: %s\n", st.message().c_str());
        return 2;
      }
    } else if (std::strcmp(argv[i], "--precision") == 0 && has_value) {
      if (Status st = runtime::parse_precision(argv[++i], &options); !st.is_ok()) {
        std::fprintf(stderr, "i2a bench: %s\n", st.message().c_str());
        return 2;
      }
    } else if (std::strcmp(argv[i], "--json") == 0 && has_value) {
      json = argv[++i];
    } else {
      return usage();
    }
  }
  if (threads != 1 && threads != 2) {
    std::fprintf(stderr, "i2a bench: --threads must be 1 or 2, got %d\n", threads);
    return 2;
  }
  if (runs < 1) {
    std::fprintf(stderr, "i2a bench: --runs must be >= 1\n");
    return 2;
  }
  if (Status st = kernels::init_kernels(); !st.is_ok()) return fail(st.message());
  const kernels::Isa isa = kernels::kernel_table().isa;
  if (policy.empty()) {
    model_format::PolicyConfig c = config == "paper" ? model_format::paper_config() : model_format::small_config();
    c.bounds_min = {-0.15, -0.6, 0.67};
    c.bounds_max = {0.69, 0.56, 1.55};
    c.bounds_source = "bench";
    policy = (std::filesystem::temp_directory_path() / ("i2a_bench_" + config + ".i2a")).string();
    auto tensors = model_format::synthesize_tensors(&c, 1);
    if (Status st = model_format::write_policy_file(policy, c, tensors); !st.is_ok()) return fail(st.message());
  }
  const double peak1_start = measure_peak(isa, 1), peakn_start = measure_peak(isa, threads);

  options.threads = threads;
  options.max_batch = 1;
  options.max_traj_len = 1;
  std::vector<double> load_ms, image_ms, rest_ms, step_ms, total_ms;
  double uncached_ms = 0;
  std::unique_ptr<runtime::Engine> engine;
  for (int r = 0; r < runs; ++r) {
    const Clock::time_point t0 = Clock::now();
    auto e = runtime::Engine::load(policy);
    if (!e.is_ok()) return fail(e.status().message());
    if (Status st = e.value()->prepare(options); !st.is_ok()) return fail(st.message());
    load_ms.push_back(ms_since(t0));
    engine = std::move(e.value());
  }
  const model_format::PolicyConfig& c = engine->config();
  Inputs x = make_inputs(c);
  std::unique_ptr<runtime::LoadedInputs> loaded;
  if (!inputs_dir.empty()) {
    auto l = runtime::load_input_dir(inputs_dir, c);
    if (!l.is_ok()) return fail(l.status().message());
    loaded = std::move(l.value());
    if (loaded->inputs.rgb.dim(0) != 1 || loaded->inputs.traj_len != 1)
      return fail("inputs '" + inputs_dir + "': the benchmark runs B = 1, L = 1");
    x.in = loaded->inputs;
  }
  // An opt-in mode is measured against the default engine (trained sampler,
  // fp32) on the same inputs and seed, alternating run by run so that both
  // see the same load.
  const bool opt_in = !runtime::is_default_mode(options);
  std::unique_ptr<runtime::Engine> reference;
  if (opt_in) {
    auto e = runtime::Engine::load(policy);
    if (!e.is_ok()) return fail(e.status().message());
    runtime::EngineOptions ref_options;
    ref_options.threads = threads;
    ref_options.max_batch = 1;
    ref_options.max_traj_len = 1;
    if (Status st = e.value()->prepare(ref_options); !st.is_ok()) return fail(st.message());
    reference = std::move(e.value());
  }
  std::vector<float> out(8), ref_out(8);
  std::vector<double> cpu_total_ms, ref_total_ms, ref_cpu_ms, ref_step_ms;
  for (int r = 0; r <= runs; ++r) {  // run 0: uncached (first call of an episode)
    runtime::NoiseSource n;
    n.seed = 1;
    if (reference != nullptr) {
      const double c0 = cpu_ms();
      if (Status st = reference->infer(x.in, n, ref_out); !st.is_ok()) return fail(st.message());
      if (r > 0) {
        ref_cpu_ms.push_back(cpu_ms() - c0);
        ref_total_ms.push_back(reference->last_timing().total_ms);
        for (double v : reference->last_step_times()) ref_step_ms.push_back(v);
      }
    }
    const double c0 = cpu_ms();
    if (Status st = engine->infer(x.in, n, out); !st.is_ok()) return fail(st.message());
    const double cpu = cpu_ms() - c0;
    const runtime::InferenceTiming& t = engine->last_timing();
    for (double v : engine->last_image_times()) image_ms.push_back(v);
    if (r == 0) {
      uncached_ms = t.total_ms;
      continue;
    }
    rest_ms.push_back(t.encoder_ms - t.images_ms);
    for (double v : engine->last_step_times()) step_ms.push_back(v);
    total_ms.push_back(t.total_ms);
    cpu_total_ms.push_back(cpu);
  }
  const double peak1 = std::max(peak1_start, measure_peak(isa, 1));
  const double peakn = std::max(peakn_start, measure_peak(isa, threads));

  const runtime::StageFlops flops = runtime::count_flops(c, 1, 1);
  const int64_t steps = static_cast<int64_t>(engine->last_step_times().size());
  const double steady_flops = flops.backbone_fpn + flops.encoder_rest + flops.denoising_step * static_cast<double>(steps);
  const StageResult stages[] = {{"load", stat_of(load_ms), 0},
                                {"backbone_fpn", stat_of(image_ms), flops.backbone_fpn},
                                {"encoder_rest", stat_of(rest_ms), flops.encoder_rest},
                                {"denoising_step", stat_of(step_ms), flops.denoising_step},
                                {"full_inference", stat_of(total_ms), steady_flops}};
  const std::string mode = "sampler " + runtime::sampler_mode_name(options) + ", precision " +
                           runtime::precision_name(options) + runtime::bf16_kernel_note(options, kernels::kernel_table());
  std::printf("i2a bench: %s, isa %s, %d thread%s, %d runs (B = 1, L = 1, %lld steps, %s%s)\n", policy.c_str(),
              kernels::isa_name(isa), threads, threads > 1 ? "s" : "", runs, static_cast<long long>(steps),
              mode.c_str(), opt_in ? ": OPT-IN faster mode, not the default" : ", the default");
  std::printf("FMA peak (16 chains, unrolled): 1 core %.1f GFLOP/s, %d cores %.1f GFLOP/s (start %.1f / %.1f)\n",
              peak1, threads, peakn, peak1_start, peakn_start);
  std::printf("%-16s %10s %10s %10s %9s %9s %8s\n", "stage", "median ms", "p99 ms", "max ms", "GFLOP", "GFLOP/s",
              "of peak");
  for (const StageResult& s : stages) {
    const double gf = s.flops > 0 && s.time.median > 0 ? s.flops / s.time.median * 1e-6 : 0;
    std::printf("%-16s %10.2f %10.2f %10.2f %9.3f %9.1f %7.1f%%\n", s.name, s.time.median, s.time.p99, s.time.max,
                s.flops * 1e-9, gf, 100.0 * gf / peakn);
  }
  std::printf("full inference uncached (first call, goal camera computed): %.1f ms\n", uncached_ms);
  const Stat cpu_stat = stat_of(cpu_total_ms), ref_stat = stat_of(ref_total_ms), ref_cpu_stat = stat_of(ref_cpu_ms);
  const Stat ref_step_stat = stat_of(ref_step_ms);
  Deviation dev, spread;
  if (opt_in) {
    dev = deviation_of(out, ref_out);
    // Scale: the default sampler's own spread between two seeds (DDPM draws
    // noise at every step; DDIM draws only x_T), so a deviation of that
    // order is the sampler's randomness, not an error of the mode.
    std::vector<float> seed2(8);
    runtime::NoiseSource n2;
    n2.seed = 2;
    if (Status st = reference->infer(x.in, n2, seed2); !st.is_ok()) return fail(st.message());
    spread = deviation_of(seed2, ref_out);
    std::printf("opt-in mode (%s): deviation from the %u-step fp32 DDPM result (same inputs, seed 1): position "
                "%.3g m, rotation %.3g rad, openness %.3g\n",
                mode.c_str(), c.diffusion.inference_steps, dev.position_m, dev.rotation_rad, dev.openness);
    std::printf("  for scale, the default's seed 2 against seed 1: position %.3g m, rotation %.3g rad, openness %.3g\n",
                spread.position_m, spread.rotation_rad, spread.openness);
    std::printf("opt-in mode (%s): full inference median %.1f ms wall / %.1f ms CPU against the default's %.1f / "
                "%.1f ms (alternated, %d runs each): %.3fx wall, %.3fx CPU\n",
                mode.c_str(), stages[4].time.median, cpu_stat.median, ref_stat.median, ref_cpu_stat.median, runs,
                stages[4].time.median / ref_stat.median, cpu_stat.median / ref_cpu_stat.median);
    std::printf("opt-in mode (%s): denoising step median %.2f ms against the default's %.2f ms: %.3fx\n", mode.c_str(),
                stages[3].time.median, ref_step_stat.median, stages[3].time.median / ref_step_stat.median);
  }

  if (!json.empty()) {
    FILE* f = std::fopen(json.c_str(), "w");
    if (f == nullptr) return fail("cannot write '" + json + "'");
    std::fprintf(f, "{\n  \"policy\": \"%s\",\n  \"isa\": \"%s\",\n  \"threads\": %d,\n  \"runs\": %d,\n",
                 policy.c_str(), kernels::isa_name(isa), threads, runs);
    std::fprintf(f, "  \"peak_gflops_1core\": %.3f,\n  \"peak_gflops\": %.3f,\n", peak1, peakn);
    std::fprintf(f, "  \"full_inference_uncached_ms\": %.3f,\n", uncached_ms);
    std::fprintf(f, "  \"full_inference_cpu_median_ms\": %.3f,\n", cpu_stat.median);
    std::fprintf(f, "  \"sampler\": \"%s\",\n  \"precision\": \"%s\",\n  \"opt_in_mode\": %s,\n",
                 runtime::sampler_mode_name(options).c_str(), runtime::precision_name(options),
                 opt_in ? "true" : "false");
    if (opt_in) {
      std::fprintf(f,
                   "  \"deviation_from_default\": {\"reference\": \"ddpm %u steps, fp32\", \"position_m\": %.6g, "
                   "\"rotation_rad\": %.6g, \"openness\": %.6g},\n",
                   c.diffusion.inference_steps, dev.position_m, dev.rotation_rad, dev.openness);
      std::fprintf(f,
                   "  \"default_seed_spread\": {\"seeds\": [1, 2], \"position_m\": %.6g, \"rotation_rad\": %.6g, "
                   "\"openness\": %.6g},\n",
                   spread.position_m, spread.rotation_rad, spread.openness);
      std::fprintf(f,
                   "  \"default_full_inference\": {\"median_ms\": %.4f, \"cpu_median_ms\": %.4f, \"wall_ratio\": %.4f, "
                   "\"cpu_ratio\": %.4f},\n",
                   ref_stat.median, ref_cpu_stat.median, stages[4].time.median / ref_stat.median,
                   cpu_stat.median / ref_cpu_stat.median);
      std::fprintf(f, "  \"default_denoising_step\": {\"median_ms\": %.4f, \"ratio\": %.4f},\n", ref_step_stat.median,
                   stages[3].time.median / ref_step_stat.median);
    }
    for (const StageResult& s : stages) {
      const double gf = s.flops > 0 && s.time.median > 0 ? s.flops / s.time.median * 1e-6 : 0;
      std::fprintf(f,
                   "  \"%s\": {\"median_ms\": %.4f, \"p99_ms\": %.4f, \"max_ms\": %.4f, \"samples\": %zu, "
                   "\"gflop\": %.6f, \"gflops\": %.3f, \"peak_share\": %.4f}%s\n",
                   s.name, s.time.median, s.time.p99, s.time.max, s.time.samples, s.flops * 1e-9, gf, gf / peakn,
                   std::strcmp(s.name, "full_inference") == 0 ? "" : ",");
    }
    std::fprintf(f, "}\n");
    std::fclose(f);
  }
  return 0;
}

}  // namespace i2a::cli
