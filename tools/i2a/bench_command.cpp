// i2a bench [--policy POLICY | --config paper|small] [--inputs DIR] [--threads 1|2]
//           [--runs N] [--json FILE]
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
#include <algorithm>
#include <chrono>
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
               "[--runs N] [--json FILE]\n");
  return 2;
}

double ms_since(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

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

  runtime::EngineOptions options;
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
  std::vector<float> out(8);
  for (int r = 0; r <= runs; ++r) {  // run 0: uncached (first call of an episode)
    runtime::NoiseSource n;
    n.seed = 1;
    if (Status st = engine->infer(x.in, n, out); !st.is_ok()) return fail(st.message());
    const runtime::InferenceTiming& t = engine->last_timing();
    for (double v : engine->last_image_times()) image_ms.push_back(v);
    if (r == 0) {
      uncached_ms = t.total_ms;
      continue;
    }
    rest_ms.push_back(t.encoder_ms - t.images_ms);
    for (double v : engine->last_step_times()) step_ms.push_back(v);
    total_ms.push_back(t.total_ms);
  }
  const double peak1 = std::max(peak1_start, measure_peak(isa, 1));
  const double peakn = std::max(peakn_start, measure_peak(isa, threads));

  const runtime::StageFlops flops = runtime::count_flops(c, 1, 1);
  const double steady_flops = flops.full_inference - flops.backbone_fpn * (c.num_cameras - 1);
  const StageResult stages[] = {{"load", stat_of(load_ms), 0},
                                {"backbone_fpn", stat_of(image_ms), flops.backbone_fpn},
                                {"encoder_rest", stat_of(rest_ms), flops.encoder_rest},
                                {"denoising_step", stat_of(step_ms), flops.denoising_step},
                                {"full_inference", stat_of(total_ms), steady_flops}};
  std::printf("i2a bench: %s, isa %s, %d thread%s, %d runs (B = 1, L = 1, %u steps)\n", policy.c_str(),
              kernels::isa_name(isa), threads, threads > 1 ? "s" : "", runs, c.diffusion.inference_steps);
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

  if (!json.empty()) {
    FILE* f = std::fopen(json.c_str(), "w");
    if (f == nullptr) return fail("cannot write '" + json + "'");
    std::fprintf(f, "{\n  \"policy\": \"%s\",\n  \"isa\": \"%s\",\n  \"threads\": %d,\n  \"runs\": %d,\n",
                 policy.c_str(), kernels::isa_name(isa), threads, runs);
    std::fprintf(f, "  \"peak_gflops_1core\": %.3f,\n  \"peak_gflops\": %.3f,\n", peak1, peakn);
    std::fprintf(f, "  \"full_inference_uncached_ms\": %.3f,\n", uncached_ms);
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
