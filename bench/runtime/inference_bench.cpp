// bench_inference [--policy FILE | --config small|paper] [--runs N] [--batch B] [--len L]
//                 [--threads 1|2] [--reference-head-softmax] [--reference-attention]
//
// Full inferences of a policy (default: the small config with seeded
// synthetic weights, written to a temporary file) with 1 and 2 threads (or
// only --threads N): median, p99 and worst of the total, encoder and worst
// denoising step, the median process CPU time per inference (on a shared
// machine the wall clock counts preemption, the CPU time does not), and the
// 2-thread / 1-thread ratio measured in the same run. Outputs of the two
// thread counts are compared bit for bit. --reference-head-softmax selects
// EngineOptions::reference_head_softmax (the head's old softmax), so both
// contracts can be timed alternately with one binary; --reference-attention
// EngineOptions::reference_attention (the head's attention as two packed
// GEMMs around the softmax instead of the fused kernel: the same bits).
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "model_format/policy_writer.h"
#include "model_format/synthetic_policy.h"
#include "runtime/policy_engine.h"

namespace {

using namespace i2a;

double percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  const size_t i = std::min(v.size() - 1, static_cast<size_t>(p * static_cast<double>(v.size() - 1) + 0.5));
  return v[i];
}

struct Inputs {
  std::vector<float> rgb, pcd, instruction, gripper, gt;
  runtime::PolicyInputs in;
};

Inputs make_inputs(const model_format::PolicyConfig& c, int64_t B, int64_t L) {
  Inputs x;
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  const int64_t n = B * c.num_cameras * 3 * c.image_height * c.image_width;
  x.rgb.resize(static_cast<size_t>(n));
  x.pcd.resize(static_cast<size_t>(n));
  for (auto& v : x.rgb) v = u(rng);
  for (size_t i = 0; i < x.pcd.size(); ++i) {
    const size_t axis = (i / (c.image_height * c.image_width)) % 3;
    x.pcd[i] = static_cast<float>(c.bounds_min[axis] + (c.bounds_max[axis] - c.bounds_min[axis]) * static_cast<double>(u(rng)));
  }
  x.instruction.resize(static_cast<size_t>(B * c.instruction_tokens * c.instruction_dim));
  for (auto& v : x.instruction) v = u(rng) - 0.5f;
  x.gripper.resize(static_cast<size_t>(B * c.nhist * 8));
  for (int64_t r = 0; r < B * c.nhist; ++r) {
    float* g = x.gripper.data() + r * 8;
    for (size_t a = 0; a < 3; ++a) g[a] = static_cast<float>(0.5 * (c.bounds_min[a] + c.bounds_max[a]));
    g[3] = 0, g[4] = 0, g[5] = 0, g[6] = 1, g[7] = 1;
  }
  x.gt.assign(static_cast<size_t>(B * 16), 0.0f);
  for (int64_t b = 0; b < B; ++b)
    for (int i = 0; i < 4; ++i) x.gt[static_cast<size_t>(b * 16 + i * 5)] = 1.0f;
  const int64_t H = c.image_height, W = c.image_width, nc = c.num_cameras;
  x.in.rgb = runtime::TensorSpan::of(x.rgb, {B, nc, 3, H, W});
  x.in.pcd = runtime::TensorSpan::of(x.pcd, {B, nc, 3, H, W});
  if (c.use_instruction)
    x.in.instruction = runtime::TensorSpan::of(x.instruction, {B, int64_t{c.instruction_tokens}, int64_t{c.instruction_dim}});
  x.in.curr_gripper = runtime::TensorSpan::of(x.gripper, {B, int64_t{c.nhist}, 8});
  if (c.has_transformation_token()) x.in.gt_matrix = runtime::TensorSpan::of(x.gt, {B, 4, 4});
  x.in.traj_len = L;
  return x;
}

double process_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

}  // namespace

int main(int argc, char** argv) {
  std::string policy, config = "small";
  int runs = 5;
  int64_t B = 1, L = 1;
  int only_threads = 0;
  bool reference_head_softmax = false, reference_attention = false;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--reference-head-softmax")) reference_head_softmax = true;
    if (!std::strcmp(argv[i], "--reference-attention")) reference_attention = true;
  }
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--reference-head-softmax") || !std::strcmp(argv[i], "--reference-attention")) {
      --i;
      continue;
    }
    if (!std::strcmp(argv[i], "--policy")) policy = argv[i + 1];
    else if (!std::strcmp(argv[i], "--config")) config = argv[i + 1];
    else if (!std::strcmp(argv[i], "--runs")) runs = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--batch")) B = std::atoll(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--len")) L = std::atoll(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--threads")) only_threads = std::atoi(argv[i + 1]);
  }
  if (policy.empty()) {
    model_format::PolicyConfig c = config == "paper" ? model_format::paper_config() : model_format::small_config();
    c.bounds_min = {-0.15, -0.6, 0.67};
    c.bounds_max = {0.69, 0.56, 1.55};
    c.bounds_source = "bench";
    policy = (std::filesystem::temp_directory_path() / ("i2a_bench_" + config + ".i2a")).string();
    auto tensors = model_format::synthesize_tensors(&c, 1);
    const Status st = model_format::write_policy_file(policy, c, tensors);
    if (!st.is_ok()) {
      std::fprintf(stderr, "bench: %s\n", st.message().c_str());
      return 1;
    }
  }
  std::vector<float> outputs[3];
  double median_total[3] = {0, 0, 0};
  for (int threads = 1; threads <= 2; ++threads) {
    if (only_threads != 0 && threads != only_threads) continue;
    auto engine = runtime::Engine::load(policy);
    if (!engine.is_ok()) {
      std::fprintf(stderr, "bench: %s\n", engine.status().message().c_str());
      return 1;
    }
    runtime::EngineOptions o;
    o.threads = threads;
    o.max_batch = B;
    o.max_traj_len = L;
    o.reference_head_softmax = reference_head_softmax;
    o.reference_attention = reference_attention;
    if (Status st = engine.value()->prepare(o); !st.is_ok()) {
      std::fprintf(stderr, "bench: %s\n", st.message().c_str());
      return 1;
    }
    const auto& c = engine.value()->config();
    Inputs x = make_inputs(c, B, L);
    std::vector<double> total, enc, step, cpu;
    outputs[threads].resize(static_cast<size_t>(B * L * 8));
    for (int r = 0; r < runs; ++r) {
      runtime::NoiseSource n;
      n.seed = 1;
      const double cpu0 = process_cpu_ms();
      if (Status st = engine.value()->infer(x.in, n, outputs[threads]); !st.is_ok()) {
        std::fprintf(stderr, "bench: %s\n", st.message().c_str());
        return 1;
      }
      cpu.push_back(process_cpu_ms() - cpu0);
      const auto& t = engine.value()->last_timing();
      total.push_back(t.total_ms);
      enc.push_back(t.encoder_ms);
      step.push_back(t.worst_step_ms);
    }
    median_total[threads] = percentile(total, 0.5);
    std::printf("%s, B=%lld L=%lld, %d thread%s, %d runs, %s head softmax, %s attention, arena %.1f MiB\n", policy.c_str(),
                static_cast<long long>(B), static_cast<long long>(L), threads, threads > 1 ? "s" : "", runs,
                reference_head_softmax ? "reference" : "deferred",
                reference_head_softmax ? "packed-GEMM" : (reference_attention ? "packed-GEMM" : "fused"),
                static_cast<double>(engine.value()->arena_report().total_bytes) / 1048576.0);
    std::printf("  inference   median %9.1f ms  p99 %9.1f  worst %9.1f\n", percentile(total, 0.5), percentile(total, 0.99),
                percentile(total, 1.0));
    std::printf("  encoder     median %9.1f ms  p99 %9.1f  worst %9.1f\n", percentile(enc, 0.5), percentile(enc, 0.99),
                percentile(enc, 1.0));
    std::printf("  worst step  median %9.2f ms  p99 %9.2f  worst %9.2f\n", percentile(step, 0.5), percentile(step, 0.99),
                percentile(step, 1.0));
    std::printf("  cpu time    median %9.1f ms per inference (process, all threads)\n", percentile(cpu, 0.5));
  }
  if (only_threads != 0) return 0;
  std::printf("ratio 2 threads / 1 thread (median inference): %.3f\n", median_total[2] / median_total[1]);
  const bool same = std::memcmp(outputs[1].data(), outputs[2].data(), outputs[1].size() * sizeof(float)) == 0;
  std::printf("outputs 1 vs 2 threads: %s\n", same ? "bit-identical" : "DIFFER");
  return same ? 0 : 1;
}
