#include "model_format/policy_config.h"

#include <cmath>
#include <string>

namespace i2a::model_format {

const char* architecture_name(Architecture a) {
  switch (a) {
    case Architecture::kImagine2Act: return "imagine2act";
    case Architecture::kDiffuserActor: return "diffuser_actor";
    case Architecture::kImagine2ActVectorToken: return "imagine2act_vector_token";
    case Architecture::kImagine2ActGoalAnchor: return "imagine2act_goal_anchor";
  }
  return "unknown";
}

uint16_t format_minor_for(Architecture a) {
  switch (a) {
    case Architecture::kImagine2ActVectorToken: return 1;
    case Architecture::kImagine2ActGoalAnchor: return 2;
    case Architecture::kImagine2Act:
    case Architecture::kDiffuserActor: return 0;
  }
  return 0;
}

PolicyConfig paper_config() {
  PolicyConfig c;
  c.bounds_min = {-0.11010312378406525, -0.5557904028892517, 0.712871036529541};
  c.bounds_max = {0.6481326603889466, 0.5183594608306885, 1.511603512763977};
  c.bounds_source = "18_peract_tasks_location_bounds.json: union of 17 tasks, buffer 0.04";
  return c;
}

PolicyConfig small_config() {
  PolicyConfig c = paper_config();
  c.backbone_width = 8;
  return c;
}

namespace {

Status bad(const std::string& field, const std::string& what) {
  return Status::error("metadata '" + field + "': " + what);
}

bool is_hex64(const std::string& s) {
  if (s.size() != 64) return false;
  for (char ch : s)
    if (!((ch >= '0' && ch <= '9') || (ch >= 'a' && ch <= 'f'))) return false;
  return true;
}

}  // namespace

Status validate_config(const PolicyConfig& c) {
  // Upper limits keep every derived size far from overflow and reject files
  // that cannot be a policy of this family.
  auto in_range = [](uint32_t v, uint32_t lo, uint32_t hi) { return v >= lo && v <= hi; };
  if (!in_range(c.embedding_dim, 6, 4096)) return bad("model.embedding_dim", "must be in [6, 4096], got " + std::to_string(c.embedding_dim));
  if (!in_range(c.num_heads, 1, 256)) return bad("model.num_heads", "must be in [1, 256], got " + std::to_string(c.num_heads));
  if (c.embedding_dim % c.num_heads != 0)
    return bad("model.num_heads", std::to_string(c.num_heads) + " does not divide embedding_dim " + std::to_string(c.embedding_dim));
  if (c.embedding_dim % 6 != 0)
    return bad("model.embedding_dim", "must be divisible by 6 (3D rotary code with sin/cos pairs), got " + std::to_string(c.embedding_dim));
  if (c.embedding_dim % 2 != 0 || c.embedding_dim < 4) return bad("model.embedding_dim", "sinusoidal time code needs an even F >= 4");
  if (!in_range(c.nhist, 1, 64)) return bad("model.nhist", "must be in [1, 64], got " + std::to_string(c.nhist));
  if (!in_range(c.num_cameras, 1, 8)) return bad("model.num_cameras", "must be in [1, 8], got " + std::to_string(c.num_cameras));
  if (!in_range(c.image_height, 32, 2048) || c.image_height % 32 != 0)
    return bad("model.image_size", "height must be a multiple of 32 in [32, 2048], got " + std::to_string(c.image_height));
  if (!in_range(c.image_width, 32, 2048) || c.image_width % 32 != 0)
    return bad("model.image_size", "width must be a multiple of 32 in [32, 2048], got " + std::to_string(c.image_width));
  if (!in_range(c.instruction_tokens, 1, 1024)) return bad("model.instruction_tokens", "must be in [1, 1024]");
  if (!in_range(c.instruction_dim, 1, 8192)) return bad("model.instruction_dim", "must be in [1, 8192]");
  if (!in_range(c.fps_factor, 1, 1024)) return bad("model.fps_factor", "must be in [1, 1024], got " + std::to_string(c.fps_factor));
  if (c.relative) return bad("model.relative", "relative actions are not supported by format 1.0");
  for (size_t i = 0; i < 4; ++i)
    if (!in_range(c.backbone_layers[i], 1, 64)) return bad("backbone.layers", "each stage needs 1..64 blocks");
  if (!in_range(c.backbone_width, 2, 512) || c.backbone_width % 2 != 0)
    return bad("backbone.width", "must be even and in [2, 512], got " + std::to_string(c.backbone_width));
  for (size_t i = 0; i < 3; ++i) {
    if (!std::isfinite(c.rgb_mean[i])) return bad("backbone.rgb_mean", "must be finite");
    if (!std::isfinite(c.rgb_std[i]) || !(c.rgb_std[i] > 0.0f)) return bad("backbone.rgb_std", "must be finite and > 0");
  }
  struct Count { const char* key; uint32_t value; uint32_t lo; };
  const Count counts[] = {
      {"encoder.vl_attention_layers", c.vl_attention_layers, c.use_instruction ? 1u : 0u},
      {"encoder.gripper_context_layers", c.gripper_context_layers, 1},
      {"head.lang_attention_layers", c.lang_attention_layers, c.use_instruction ? 1u : 0u},
      {"head.cross_attn_layers", c.cross_attn_layers, 1},
      {"head.self_attn_layers", c.self_attn_layers, 1},
      {"head.rotation_self_attn_layers", c.rotation_self_attn_layers, 1},
      {"head.position_self_attn_layers", c.position_self_attn_layers, 1},
  };
  for (const Count& k : counts)
    if (k.value < k.lo || k.value > 64) return bad(k.key, "must be in [" + std::to_string(k.lo) + ", 64], got " + std::to_string(k.value));
  if (!c.use_instruction && (c.vl_attention_layers != 0 || c.lang_attention_layers != 0))
    return bad("model.use_instruction", "is false but language attention layers are present");
  for (size_t i = 0; i < 3; ++i) {
    if (!std::isfinite(c.bounds_min[i]) || !std::isfinite(c.bounds_max[i]))
      return bad("workspace.bounds", "must be finite");
    if (!(c.bounds_min[i] < c.bounds_max[i]))
      return bad("workspace.bounds", "min must be < max on axis " + std::string(1, "xyz"[i]) + ", got " +
                                         std::to_string(c.bounds_min[i]) + " >= " + std::to_string(c.bounds_max[i]));
  }
  if (!std::isfinite(c.bounds_buffer) || c.bounds_buffer < 0) return bad("workspace.bounds_buffer", "must be finite and >= 0");
  const DiffusionConfig& d = c.diffusion;
  if (!in_range(d.train_timesteps, 1, 10000)) return bad("diffusion.train_timesteps", "must be in [1, 10000]");
  if (!in_range(d.inference_steps, 1, d.train_timesteps) || d.train_timesteps % d.inference_steps != 0)
    return bad("diffusion.inference_steps", "must divide train_timesteps " + std::to_string(d.train_timesteps) +
                                                ", got " + std::to_string(d.inference_steps));
  if (!std::isfinite(d.clip_sample_range) || !(d.clip_sample_range > 0)) return bad("diffusion.clip_sample_range", "must be > 0");
  auto beta_ok = [](double s, double e) { return std::isfinite(s) && std::isfinite(e) && s > 0 && e > s && e < 1; };
  if (!beta_ok(d.position_beta_start, d.position_beta_end)) return bad("diffusion.position.beta_start", "need 0 < start < end < 1");
  if (!beta_ok(d.rotation_beta_start, d.rotation_beta_end)) return bad("diffusion.rotation.beta_start", "need 0 < start < end < 1");
  if (!is_hex64(c.source_sha256)) return bad("general.source_sha256", "must be 64 lowercase hex digits");
  if (c.exporter_version.empty()) return bad("general.exporter_version", "must not be empty");
  return Status::ok();
}

}  // namespace i2a::model_format
