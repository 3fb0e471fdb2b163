#include "demo/policy.h"

#include <fstream>
#include <iterator>

#include <xxhash.h>

#include "common/splitmix64.h"

namespace i2a::demo {

uint64_t inference_seed(uint64_t noise_seed, int k) {
  SplitMix64 g(noise_seed ^ (0x9e3779b97f4a7c15ULL * static_cast<uint64_t>(k + 1)));
  return g.next();
}

Result<uint64_t> file_checksum(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return Status::error("cannot open '" + path + "'");
  std::vector<char> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  return static_cast<uint64_t>(XXH64(bytes.data(), bytes.size(), 0));
}

Result<std::unique_ptr<EnginePolicy>> EnginePolicy::load(const std::string& path, int threads) {
  if (threads != 1 && threads != 2) return Status::error("policy: threads must be 1 or 2, got " + std::to_string(threads));
  Result<std::unique_ptr<runtime::Engine>> engine = runtime::Engine::load(path);
  if (!engine.is_ok()) return engine.status();
  auto p = std::unique_ptr<EnginePolicy>(new EnginePolicy());
  p->engine_ = std::move(engine.value());
  const model_format::PolicyConfig& c = p->engine_->config();
  if (c.image_height != c.image_width) {
    return Status::error("policy '" + path + "': images of " + std::to_string(c.image_height) + "x" + std::to_string(c.image_width) +
                         ", the demo's cameras are square");
  }
  p->shape_.image_size = static_cast<int>(c.image_height);
  p->shape_.ncam = c.num_cameras;
  p->shape_.nhist = c.nhist;
  p->shape_.gripper_dim = 8;
  p->shape_.tokens = c.instruction_tokens;
  p->shape_.dim = c.instruction_dim;
  p->shape_.uses_instruction = c.use_instruction;
  p->shape_.uses_t_obj = c.has_transformation_token();
  p->shape_.t_obj_origin = c.has_goal_anchors();
  p->shape_.quaternion_xyzw = c.quaternion_order == model_format::QuaternionOrder::kXyzw;
  p->shape_.traj_len = 1;
  if (c.num_cameras < 1 || c.num_cameras > 2) return Status::error("policy '" + path + "': " + std::to_string(c.num_cameras) + " cameras, the demo has 1 or 2 (front, imagined goal)");
  runtime::EngineOptions options;
  options.threads = threads;
  options.max_batch = 1;
  options.max_traj_len = 1;
  I2A_RETURN_IF_ERROR(p->engine_->prepare(options));
  Result<uint64_t> sum = file_checksum(path);
  if (!sum.is_ok()) return sum.status();
  p->checksum_ = sum.value();
  p->threads_ = threads;
  p->path_ = path;
  return p;
}

Status EnginePolicy::predict(const PolicyObservation& observation, uint64_t seed, std::span<float> out) {
  runtime::NoiseSource noise;
  noise.seed = seed;
  return engine_->infer(*observation.inputs, noise, out);
}

StageTiming EnginePolicy::last_timing() const {
  const runtime::InferenceTiming& t = engine_->last_timing();
  return {t.encoder_ms, t.denoise_ms, t.total_ms};
}

Status OraclePolicy::predict(const PolicyObservation& observation, uint64_t, std::span<float> out) {
  if (observation.k < 0 || observation.k >= world::kKeyposeCount) {
    return Status::error("oracle: the expert has " + std::to_string(world::kKeyposeCount) + " keyposes, asked for keypose " + std::to_string(observation.k));
  }
  const std::array<float, 8> v = plan_.keyposes[static_cast<size_t>(observation.k)].as_vector();
  std::copy(v.begin(), v.end(), out.begin());
  return Status::ok();
}

}  // namespace i2a::demo
