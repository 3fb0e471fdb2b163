// The policy the episode runner asks for the next keypose (L = 1) or
// trajectory (L > 1): a small interface so that the whole pipeline (world,
// goal stage, collision check, planner, 1 kHz loop, simulator) can be
// driven by the trained network (EnginePolicy, the C++ runtime) or by the
// scripted expert's keyposes (OraclePolicy), which proves the plumbing
// independently of how well the network is trained.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "common/status.h"
#include "runtime/policy_engine.h"
#include "world/expert.h"

namespace i2a::demo {

// What the policy sees (B = 1); the spans are owned by the caller.
struct PolicyObservation {
  int k = 0;                         // keypose index in the episode
  const runtime::PolicyInputs* inputs = nullptr;
};

struct PolicyShape {
  int image_size = 128;              // H = W of every camera
  int64_t ncam = 2, nhist = 3, gripper_dim = 8, tokens = 53, dim = 512, traj_len = 1;
  bool uses_instruction = true, uses_t_obj = true;
  bool t_obj_origin = false;         // gt_matrix about the world origin (goal-anchor policies), else centroid
  bool quaternion_xyzw = true;
};

struct StageTiming {
  double encoder_ms = 0, denoise_ms = 0, total_ms = 0;
};

class Policy {
 public:
  virtual ~Policy() = default;
  virtual const PolicyShape& shape() const = 0;
  virtual std::string kind() const = 0;  // "engine" or "oracle"
  // Writes traj_len * 8 floats (xyz, quaternion in the shape's order, openness).
  virtual Status predict(const PolicyObservation& observation, uint64_t seed, std::span<float> out) = 0;
  virtual StageTiming last_timing() const { return {}; }
};

// The C++ runtime on a policy file.
class EnginePolicy final : public Policy {
 public:
  static Result<std::unique_ptr<EnginePolicy>> load(const std::string& path, int threads);
  const PolicyShape& shape() const override { return shape_; }
  std::string kind() const override { return "engine"; }
  Status predict(const PolicyObservation& observation, uint64_t seed, std::span<float> out) override;
  StageTiming last_timing() const override;
  uint64_t checksum() const { return checksum_; }
  int threads() const { return threads_; }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::unique_ptr<runtime::Engine> engine_;
  PolicyShape shape_;
  uint64_t checksum_ = 0;
  int threads_ = 1;
};

// The scripted expert's keyposes for this episode's plan (world/expert.h),
// one per call in order, whatever the observation: the oracle.
class OraclePolicy final : public Policy {
 public:
  OraclePolicy(const world::ExpertPlan& plan, int image_size) : plan_(plan) { shape_.image_size = image_size; }
  const PolicyShape& shape() const override { return shape_; }
  std::string kind() const override { return "oracle"; }
  Status predict(const PolicyObservation& observation, uint64_t seed, std::span<float> out) override;

 private:
  world::ExpertPlan plan_;
  PolicyShape shape_;
};

// The seed of inference k of an episode (SplitMix64 of the two).
uint64_t inference_seed(uint64_t noise_seed, int k);

// XXH64 of a file (the policy's identity in the flight log).
Result<uint64_t> file_checksum(const std::string& path);

}  // namespace i2a::demo
