#include "model_format/policy_layout.h"

#include <string>

namespace i2a::model_format {
namespace {

using Init = ExpectedTensor::Init;

class LayoutBuilder {
 public:
  void add(std::string name, std::vector<uint64_t> shape, Init init = Init::kFanIn) {
    out_.push_back({std::move(name), DType::kF32, std::move(shape), init});
  }
  void linear(const std::string& prefix, uint64_t out, uint64_t in, bool bias = true) {
    add(prefix + ".weight", {out, in});
    if (bias) add(prefix + ".bias", {out}, Init::kSmall);
  }
  void conv(const std::string& prefix, uint64_t out, uint64_t in, uint64_t k) {
    add(prefix + ".weight", {out, in, k, k});
    add(prefix + ".bias", {out}, Init::kSmall);
  }
  void layer_norm(const std::string& prefix, uint64_t f) {
    add(prefix + ".weight", {f}, Init::kOnes);
    add(prefix + ".bias", {f}, Init::kSmall);
  }
  void mha(const std::string& prefix, uint64_t f) {
    add(prefix + ".in_proj_weight", {3 * f, f});
    add(prefix + ".in_proj_bias", {3 * f}, Init::kSmall);
    linear(prefix + ".out_proj", f, f);
  }
  // FFWRelative{Cross,Self}AttentionModule: attn_layers.i then ffw_layers.i.
  void attention_module(const std::string& prefix, uint64_t f, uint32_t layers, bool adaln) {
    for (uint32_t i = 0; i < layers; ++i) {
      const std::string p = prefix + ".attn_layers." + std::to_string(i);
      mha(p + ".multihead_attn", f);
      layer_norm(p + ".norm", f);
      if (adaln) linear(p + ".adaln.modulation.1", 2 * f, f);
    }
    for (uint32_t i = 0; i < layers; ++i) {
      const std::string p = prefix + ".ffw_layers." + std::to_string(i);
      linear(p + ".linear1", f, f);
      linear(p + ".linear2", f, f);
      layer_norm(p + ".norm", f);
      if (adaln) linear(p + ".adaln.modulation.1", 2 * f, f);
    }
  }
  // ParallelAttention layers (language): cross_12 + norm_12 (+ FFN + norm_122).
  void parallel_attention(const std::string& prefix, uint64_t f, uint32_t layers, bool ffn) {
    for (uint32_t i = 0; i < layers; ++i) {
      const std::string p = prefix + ".layers." + std::to_string(i);
      mha(p + ".cross_12", f);
      layer_norm(p + ".norm_12", f);
      if (ffn) {
        linear(p + ".ffn_12.0", 4 * f, f);
        linear(p + ".ffn_12.3", f, 4 * f);
        layer_norm(p + ".norm_122", f);
      }
    }
  }
  std::vector<ExpectedTensor> take() { return std::move(out_); }

 private:
  std::vector<ExpectedTensor> out_;
};

void backbone(LayoutBuilder& b, const PolicyConfig& c) {
  const std::string p = "encoder.backbone.";
  const uint64_t w = c.backbone_width;
  b.conv(p + "conv1", w / 2, 3, 3);
  b.conv(p + "conv2", w / 2, w / 2, 3);
  b.conv(p + "conv3", w, w / 2, 3);
  uint64_t inplanes = w;
  for (uint32_t stage = 0; stage < 4; ++stage) {
    const uint64_t planes = w << stage;
    const uint32_t stride = stage == 0 ? 1 : 2;
    for (uint32_t block = 0; block < c.backbone_layers[stage]; ++block) {
      const std::string q = p + "layer" + std::to_string(stage + 1) + "." + std::to_string(block) + ".";
      b.conv(q + "conv1", planes, inplanes, 1);
      b.conv(q + "conv2", planes, planes, 3);
      b.conv(q + "conv3", planes * 4, planes, 1);
      if (block == 0 && (stride > 1 || inplanes != planes * 4)) b.conv(q + "downsample.0", planes * 4, inplanes, 1);
      inplanes = planes * 4;
    }
  }
}

}  // namespace

std::vector<ExpectedTensor> expected_tensors(const PolicyConfig& c) {
  LayoutBuilder b;
  const uint64_t f = c.embedding_dim;
  const uint64_t w = c.backbone_width;

  backbone(b, c);
  // FPN over [w, 4w, 8w, 16w, 32w]; level res3 (index 2) needs inner 2..4 and layer 2.
  b.conv("encoder.feature_pyramid.inner_blocks.2.0", f, 8 * w, 1);
  b.conv("encoder.feature_pyramid.inner_blocks.3.0", f, 16 * w, 1);
  b.conv("encoder.feature_pyramid.inner_blocks.4.0", f, 32 * w, 1);
  b.conv("encoder.feature_pyramid.layer_blocks.2.0", f, f, 3);

  b.add("encoder.curr_gripper_embed.weight", {c.nhist, f});
  b.attention_module("encoder.gripper_context_head", f, c.gripper_context_layers, /*adaln=*/false);
  if (c.use_instruction) {
    b.linear("encoder.instruction_encoder", f, c.instruction_dim);
    b.parallel_attention("encoder.vl_attention.0", f, c.vl_attention_layers, /*ffn=*/true);
  }
  if (c.has_transformation_token()) {
    b.linear("encoder.transform_scalar_encoder.0", f, 1);
    b.linear("encoder.transform_scalar_encoder.2", f, f);
    b.linear("encoder.transform_len_agg", 1, 12);
  }
  if (c.has_vector_token()) {
    b.linear("encoder.transform_vector_encoder.0", f, 12);
    b.linear("encoder.transform_vector_encoder.2", f, f);
  }

  const std::string h = "prediction_head.";
  b.linear(h + "traj_encoder", f, 9);
  if (c.has_goal_anchors()) b.linear(h + "goal_anchor_encoder", f, 3 * static_cast<uint64_t>(c.nhist));
  b.linear(h + "time_emb.1", f, f);
  b.linear(h + "time_emb.3", f, f);
  const uint64_t gripper_tokens = c.nhist + (c.has_transformation_token() ? 1 : 0);
  b.linear(h + "curr_gripper_emb.0", f, gripper_tokens * f);
  b.linear(h + "curr_gripper_emb.2", f, f);
  if (c.use_instruction) b.parallel_attention(h + "traj_lang_attention.0", f, c.lang_attention_layers, /*ffn=*/false);
  b.attention_module(h + "cross_attn", f, c.cross_attn_layers, /*adaln=*/true);
  b.attention_module(h + "self_attn", f, c.self_attn_layers, true);
  b.linear(h + "rotation_proj", f, f);
  b.attention_module(h + "rotation_self_attn", f, c.rotation_self_attn_layers, true);
  b.linear(h + "rotation_predictor.0", f, f);
  b.linear(h + "rotation_predictor.2", 6, f);
  b.linear(h + "position_proj", f, f);
  b.attention_module(h + "position_self_attn", f, c.position_self_attn_layers, true);
  b.linear(h + "position_predictor.0", f, f);
  b.linear(h + "position_predictor.2", 3, f);
  b.linear(h + "openess_predictor.0", f, f);
  b.linear(h + "openess_predictor.2", 1, f);

  const uint64_t t = c.diffusion.train_timesteps;
  for (const char* part : {"position", "rotation"}) {
    b.add(std::string("diffusion.") + part + ".betas", {t}, Init::kSchedule);
    b.add(std::string("diffusion.") + part + ".alphas_cumprod", {t}, Init::kSchedule);
  }
  return b.take();
}

}  // namespace i2a::model_format
