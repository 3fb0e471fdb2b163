// Engine: runs a frozen Imagine2Act / 3D Diffuser Actor policy.
//
// Phases (as TFLite Micro):
//   load     open + validate the policy file (model_format::PolicyFile);
//   prepare  bind every weight by name (policy_layout.h), pack linear
//            weights, plan and allocate ONE 64-byte-aligned arena for a
//            maximum batch B and trajectory length L, precompute
//            input-independent tables, start the worker thread;
//   infer    validate the inputs up front (the only checks that can fail),
//            then run encoder, 100 denoising steps and output conversion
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
