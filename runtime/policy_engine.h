// Engine: runs a frozen Imagine2Act / 3D Diffuser Actor policy.
//
// Phases (as TFLite Micro):
//   load     open + validate the policy file (model_format::PolicyFile);
//   prepare  bind every weight by name (policy_layout.h), pack linear
//            weights, plan and allocate ONE 64-byte-aligned arena for a
//            maximum batch B and trajectory length L, precompute
//            input-independent tables, start the worker thread;
//   infer    validate the inputs up front (the only checks that can fail),
//            then run encoder, the denoising steps (100 trained DDPM steps
//            unless an opt-in mode is chosen) and output conversion
//            with no allocation, no lock and no I/O.
// Results are bit-identical across runs and for 1 or 2 threads.
// Not thread-safe: one infer() at a time per Engine.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include "common/status.h"
#include "model_format/policy_file.h"
#include "runtime/policy_io.h"
#include "runtime/tensor_observer.h"

namespace i2a::runtime {

// Opt-in faster modes (docs/runtime.md §10), never the default; each
// changes the result, and `i2a bench` reports by how much.
enum class SamplerMode {
  kDdpm,  // the trained DDPM, diffusion.inference_steps steps: the reference's results
  kDdim,  // deterministic DDIM (eta 0, ddim_sampler.h) over EngineOptions::ddim_steps timesteps
};
enum class HeadPrecision {
  kFp32,        // float32 Linear layers (the fma_k256 contract): the reference's results
  kBf16,        // the head's Linear layers in bf16, float32 accumulation: AMX-BF16 tiles where
                // the CPU and OS allow them, else AVX512-BF16 (packed_gemm_bf16.h)
  kBf16Avx512,  // the same on AVX512-BF16 only (the dp2_k256 contract's bits on every such CPU)
};

struct EngineOptions {
  int threads = 1;         // 1 or 2
  int64_t max_batch = 1;   // B the arena is planned for
  int64_t max_traj_len = 2;  // L the arena is planned for
  // Reuse the backbone/FPN features of cameras 1.. (the imagined goal image
  // is the same for a whole episode) when their rgb and pcd are bit-identical
  // to the previous call's: the features are then bit-identical too, so this
  // changes no result. Bypassed while an observer is attached (dumps stay
  // complete).
  bool cache_static_cameras = true;
  // Backbone and FPN convolutions: false = float32 implicit GEMM (the
  // fma_k256 order, vector kernels); true = the exact path (double
  // accumulation, rounded once; scalar). docs/runtime.md §4 gives the
  // measured deviations of both on the official golden data.
  bool exact_backbone = false;
  // Attention softmax of the denoising head: false = softmax_exp.h (FMA
  // exponential, float sum, normalisation applied to the attention output:
  // about half the instructions); true = the encoder's softmax.h (double
  // sum, normalised probabilities). docs/runtime.md §4 gives the deviations.
  bool reference_head_softmax = false;
  // The head's attention with the default softmax: false = the fused kernel
  // (kernels/attention/fused_attention.h, one pass per tile of query rows);
  // true = per head two packed GEMMs around softmax_exp (the path before
  // it). The same bits either way (tested); kept to measure against.
  bool reference_attention = false;
  // Opt-in: the denoising sampler. kDdim runs ddim_steps head calls (N in
  // 1..T dividing the T trained timesteps, else prepare refuses it by name)
  // from the same initial sample x_T as the DDPM path for the same seed,
  // and draws no other noise.
  SamplerMode sampler = SamplerMode::kDdpm;
  int64_t ddim_steps = 0;
  // Opt-in: the denoising head's Linear layers in bf16 (weights converted at
  // prepare, activations at the tile, float32 accumulation; attention,
  // LayerNorm and the encoder stay float32). Needs AVX512-BF16: prepare
  // refuses it by name on a CPU or kernel table without it.
  HeadPrecision head_precision = HeadPrecision::kFp32;
};

struct ArenaReport {
  size_t total_bytes = 0;
  size_t packed_weight_bytes = 0;  // permanent section (W^T, time table)
  size_t activation_bytes = 0;     // planned activations (overlapping by lifetime)
  size_t buffers = 0;
};

// Wall-clock time of the last successful infer() (steady clock, no
// allocation): for real-time monitoring and benchmarks.
struct InferenceTiming {
  double encoder_ms = 0;     // images, encoder, per-inference hoisting
  double denoise_ms = 0;     // all denoising steps (head + sampler)
  double worst_step_ms = 0;  // the slowest single step
  double total_ms = 0;
  int64_t cameras_from_cache = 0;  // camera images whose features were reused
  double images_ms = 0;            // backbone + FPN of the images computed (not cached)
  int64_t images_computed = 0;
};

class Engine {
 public:
  // load: opens and validates; nothing is planned yet.
  static Result<std::unique_ptr<Engine>> load(const std::string& policy_path);
  static Result<std::unique_ptr<Engine>> from_policy(std::unique_ptr<model_format::PolicyFile> policy);
  ~Engine();
  Engine(const Engine&) = delete;
  Engine& operator=(const Engine&) = delete;

  Status prepare(const EngineOptions& options);

  // out_trajectory: B * L * 8 floats. On error nothing is written.
  Status infer(const PolicyInputs& inputs, const NoiseSource& noise, std::span<float> out_trajectory,
               TensorObserver* observer = nullptr);

  const model_format::PolicyConfig& config() const;
  const ArenaReport& arena_report() const;
  const InferenceTiming& last_timing() const;
  // Per-step wall times of the last infer() (steps of the schedule) and of
  // each computed image's backbone + FPN (images_computed entries).
  std::span<const double> last_step_times() const;
  std::span<const double> last_image_times() const;
  bool prepared() const;

 private:
  Engine();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Checks inputs (and injected noise) against a policy config and the
// prepared limits; the message names the input and the problem. Exposed for
// the CLI and tests.
Status validate_inputs(const model_format::PolicyConfig& config, const EngineOptions& limits,
                       const PolicyInputs& inputs, const NoiseSource& noise);

}  // namespace i2a::runtime
