#include "tests/model_format/policy_test_util.h"

#include <xxhash.h>

#include <algorithm>
#include <cstdlib>

#include "model_format/policy_format.h"
#include "model_format/synthetic_policy.h"

namespace i2a::model_format::testing {

PolicyConfig tiny_config() {
  PolicyConfig c = paper_config();
  c.embedding_dim = 12;
  c.num_heads = 2;
  c.nhist = 2;
  c.num_cameras = 1;
  c.image_height = 32;
  c.image_width = 32;
  c.instruction_tokens = 3;
  c.instruction_dim = 8;
  c.backbone_layers = {1, 1, 1, 1};
  c.backbone_width = 2;
  c.vl_attention_layers = 1;
  c.gripper_context_layers = 1;
  c.cross_attn_layers = 1;
  c.self_attn_layers = 1;
  c.rotation_self_attn_layers = 1;
  c.position_self_attn_layers = 1;
  c.diffusion.train_timesteps = 10;
  c.diffusion.inference_steps = 10;
  return c;
}

TinyPolicy make_tiny_policy(uint64_t seed) {
  TinyPolicy p;
  p.config = tiny_config();
  p.tensors = synthesize_tensors(&p.config, seed);
  p.metadata = config_to_metadata(p.config);
  return p;
}

AlignedBytes::AlignedBytes(std::span<const uint8_t> bytes) : size_(bytes.size()) {
  const size_t alloc = std::max<size_t>(64, (bytes.size() + 63) / 64 * 64);
  data_ = static_cast<uint8_t*>(std::aligned_alloc(64, alloc));
  if (!bytes.empty()) std::memcpy(data_, bytes.data(), bytes.size());
}

AlignedBytes::~AlignedBytes() { std::free(data_); }

std::string load_error(std::span<const uint8_t> bytes) {
  AlignedBytes aligned(bytes);
  auto result = PolicyFile::from_bytes(aligned.span());
  return result.is_ok() ? std::string() : result.status().message();
}

void fix_checksums(std::vector<uint8_t>* bytes) {
  using namespace wire;
  if (bytes->size() < kHeaderSize) return;
  const uint64_t size = bytes->size();
  const uint64_t data_offset = std::min<uint64_t>(std::max<uint64_t>(peek<uint64_t>(*bytes, kOffDataOffset), kHeaderSize), size);
  poke<uint64_t>(bytes, kOffMetaChecksum, XXH64(bytes->data() + kHeaderSize, data_offset - kHeaderSize, 0));
  poke<uint64_t>(bytes, kOffDataChecksum, XXH64(bytes->data() + data_offset, size - data_offset, 0));
  poke<uint64_t>(bytes, kOffHeaderChecksum, XXH64(bytes->data(), kOffHeaderChecksum, 0));
}

}  // namespace i2a::model_format::testing
