// i2a infer --policy POLICY --inputs DIR --out DIR [--noise DIR] [--seed N]
//           [--decisions DIR] [--threads N] [--exact-backbone] [--dump]
//           [--sampler ddpm|ddim:N] [--precision fp32|bf16|bf16-avx512]
//
// Runs one inference and writes DIR/output_trajectory.npy (B, L, 8); with
// --dump also every intermediate under the official manifest's names.
// --decisions DIR replays the reference's farthest point sampling picks
// (DIR/fps_indices.npy, int64 (B, nfps)) as --noise replays its draws.
// --exact-backbone selects the double-accumulating backbone convolutions.
// --sampler ddim:N is an opt-in faster mode (N deterministic DDIM steps over
// the trained schedule, docs/runtime.md §10; not the reference's result), and
// so is --precision bf16 (the head's Linear layers in bf16: AMX-BF16 tiles
// where available, else AVX512-BF16; bf16-avx512 forces the latter). Exit
// codes: 0 ok, 1 failure (one line naming the file and the problem), 2 usage.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "common/npy.h"
#include "runtime/engine_modes.h"
#include "runtime/input_files.h"
#include "runtime/policy_engine.h"
#include "tools/i2a/commands.h"

namespace i2a::cli {
namespace {

int usage() {
  std::fprintf(stderr,
               "usage: i2a infer --policy POLICY --inputs DIR --out DIR [--noise DIR] [--seed N] "
               "[--decisions DIR] [--threads 1|2] [--exact-backbone] [--dump] [--sampler ddpm|ddim:N] "
               "[--precision fp32|bf16|bf16-avx512]\n");
  return 2;
}

// Collects sliced tensor events into whole arrays, written at the end.
class DumpObserver : public runtime::TensorObserver {
 public:
  void on_tensor(const runtime::TensorEvent& e) override {
    Entry& entry = entries_[std::string(e.name)];
    if (entry.shape.empty()) {
      entry.shape.assign(e.full_shape.begin(), e.full_shape.end());
      int64_t n = 1;
      for (int64_t d : entry.shape) n *= d;
      entry.is_i64 = e.i64 != nullptr;
      entry.f32.assign(entry.is_i64 ? 0 : static_cast<size_t>(n), 0.0f);
      entry.i64.assign(entry.is_i64 ? static_cast<size_t>(n) : 0, 0);
    }
    if (entry.is_i64) {
      std::memcpy(entry.i64.data() + e.offset, e.i64, static_cast<size_t>(e.count) * sizeof(int64_t));
    } else {
      std::memcpy(entry.f32.data() + e.offset, e.f32, static_cast<size_t>(e.count) * sizeof(float));
    }
  }
  Status write(const std::string& dir) const {
    for (const auto& [name, entry] : entries_) {
      if (name == "output_trajectory") continue;
      const std::string path = dir + "/" + name + ".npy";
      Status st = entry.is_i64 ? write_npy(path, NpyDtype::kI64, entry.shape, entry.i64.data())
                               : write_npy(path, NpyDtype::kF32, entry.shape, entry.f32.data());
      if (!st.is_ok()) return st;
    }
    return Status::ok();
  }

 private:
  struct Entry {
    std::vector<int64_t> shape;
    bool is_i64 = false;
    std::vector<float> f32;
    std::vector<int64_t> i64;
  };
  std::map<std::string, Entry> entries_;
};

int fail(const Status& st) {
  std::fprintf(stderr, "i2a infer: %s\n", st.message().c_str());
  return 1;
}

}  // namespace

int infer_main(int argc, char** argv) {
  std::string policy, inputs_dir, out_dir, noise_dir, decisions_dir;
  uint64_t seed = 0;
  int threads = 1;
  bool dump = false, exact_backbone = false;
  runtime::EngineOptions options;
  for (int i = 1; i < argc; ++i) {
    const bool has_value = i + 1 < argc;
    if (std::strcmp(argv[i], "--policy") == 0 && has_value) {
      policy = argv[++i];
    } else if (std::strcmp(argv[i], "--inputs") == 0 && has_value) {
      inputs_dir = argv[++i];
    } else if (std::strcmp(argv[i], "--out") == 0 && has_value) {
      out_dir = argv[++i];
    } else if (std::strcmp(argv[i], "--noise") == 0 && has_value) {
      noise_dir = argv[++i];
    } else if (std::strcmp(argv[i], "--seed") == 0 && has_value) {
      char* end = nullptr;
      seed = std::strtoull(argv[++i], &end, 10);
      if (*end != '\0') return usage();
    } else if (std::strcmp(argv[i], "--threads") == 0 && has_value) {
      char* end = nullptr;
      threads = static_cast<int>(std::strtol(argv[++i], &end, 10));
      if (*end != '\0') return usage();
    } else if (std::strcmp(argv[i], "--decisions") == 0 && has_value) {
      decisions_dir = argv[++i];
    } else if (std::strcmp(argv[i], "--exact-backbone") == 0) {
      exact_backbone = true;
    } else if (std::strcmp(argv[i], "--sampler") == 0 && has_value) {
      if (Status st = runtime::parse_sampler_mode(argv[++i], &options); !st.is_ok()) {
        std::fprintf(stderr, "i2a infer: %s\n", st.message().c_str());
        return 2;
      }
    } else if (std::strcmp(argv[i], "--precision") == 0 && has_value) {
      if (Status st = runtime::parse_precision(argv[++i], &options); !st.is_ok()) {
        std::fprintf(stderr, "i2a infer: %s\n", st.message().c_str());
        return 2;
      }
    } else if (std::strcmp(argv[i], "--dump") == 0) {
      dump = true;
    } else {
      return usage();
    }
  }
  if (policy.empty() || inputs_dir.empty() || out_dir.empty()) return usage();
  if (threads != 1 && threads != 2) {
    std::fprintf(stderr, "i2a infer: --threads must be 1 or 2, got %d\n", threads);
    return 2;
  }

  auto engine = runtime::Engine::load(policy);
  if (!engine.is_ok()) return fail(engine.status().with_context("policy '" + policy + "': "));
  auto loaded = runtime::load_input_dir(inputs_dir, engine.value()->config());
  if (!loaded.is_ok()) return fail(loaded.status());
  std::unique_ptr<runtime::LoadedNoise> noise;
  runtime::NoiseSource source;
  source.seed = seed;
  if (!noise_dir.empty()) {
    auto n = runtime::load_noise_dir(noise_dir);
    if (!n.is_ok()) return fail(n.status());
    noise = std::move(n.value());
    source.injected = &noise->noise;
  }
  std::unique_ptr<runtime::LoadedDecisions> decisions;
  if (!decisions_dir.empty()) {
    auto dec = runtime::load_decisions_dir(decisions_dir);
    if (!dec.is_ok()) return fail(dec.status());
    decisions = std::move(dec.value());
    source.decisions = &decisions->decisions;
  }
  const runtime::PolicyInputs& in = loaded.value()->inputs;
  const int64_t batch = in.rgb.present() ? in.rgb.dim(0) : 1;
  options.threads = threads;
  options.exact_backbone = exact_backbone;
  options.max_batch = std::max<int64_t>(batch, 1);
  options.max_traj_len = std::max<int64_t>(in.traj_len, 1);
  // Shape problems are reported against the inputs before any planning.
  Status valid = runtime::validate_inputs(engine.value()->config(), options, in, source);
  if (!valid.is_ok()) return fail(valid.with_context("inputs '" + inputs_dir + "': "));
  Status prepared = engine.value()->prepare(options);
  if (!prepared.is_ok()) return fail(prepared);

  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec) return fail(Status::error("output directory '" + out_dir + "': " + ec.message()));

  std::vector<float> trajectory(static_cast<size_t>(batch * in.traj_len * 8));
  DumpObserver observer;
  const auto t0 = std::chrono::steady_clock::now();
  Status st = engine.value()->infer(in, source, trajectory, dump ? &observer : nullptr);
  const auto t1 = std::chrono::steady_clock::now();
  if (!st.is_ok()) return fail(st.with_context("inputs '" + inputs_dir + "': "));
  if (dump) {
    Status w = observer.write(out_dir);
    if (!w.is_ok()) return fail(w);
  }
  Status w = write_npy(out_dir + "/output_trajectory.npy", NpyDtype::kF32, {batch, in.traj_len, 8}, trajectory.data());
  if (!w.is_ok()) return fail(w);
  std::fprintf(stderr, "i2a infer: %s -> %s/output_trajectory.npy (B=%lld, L=%lld, %.3f s, arena %.1f MiB, %d thread%s)\n",
               policy.c_str(), out_dir.c_str(), static_cast<long long>(batch), static_cast<long long>(in.traj_len),
               std::chrono::duration<double>(t1 - t0).count(),
               static_cast<double>(engine.value()->arena_report().total_bytes) / (1024.0 * 1024.0), threads,
               threads == 1 ? "" : "s");
  return 0;
}

}  // namespace i2a::cli
