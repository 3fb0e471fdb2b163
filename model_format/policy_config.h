// PolicyConfig: every hyper-parameter the runtime needs, parsed from a policy
// file's metadata (model_format/SPEC.md §2) or built in code (i2a synth).
//
// Units: workspace bounds in metres (world frame), buffer already applied.
// A PolicyConfig that passed validate_config() describes an architecture the
// runtime can build; policy_layout.h derives the exact tensor set from it.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "common/status.h"

namespace i2a::model_format {

// kImagine2ActVectorToken is this project's variant (format 1.1): the
// official transformation token plus a vector encoder of all 12 numbers of
// T_obj, added to it (SPEC.md §3.3, docs/training.md "The vector token").
// kImagine2ActGoalAnchor (format 1.2) adds to that nhist goal-anchor tokens
// in the head's self-attention (SPEC.md §3 item 6, docs/training.md
// "Session 7: goal anchors").
enum class Architecture : uint8_t { kImagine2Act, kDiffuserActor, kImagine2ActVectorToken, kImagine2ActGoalAnchor };
enum class QuaternionOrder : uint8_t { kXyzw, kWxyz };

// "imagine2act", "diffuser_actor", "imagine2act_vector_token", "imagine2act_goal_anchor"
const char* architecture_name(Architecture a);
// The format minor version a file of this architecture is written with
// (0 for the official architectures, so their files stay 1.0).
uint16_t format_minor_for(Architecture a);

// T_obj's translation is multiplied by this before the vector encoder
// (metres to decimetres; exact in float32).
inline constexpr float kVectorTokenTranslationScale = 10.0f;

struct DiffusionConfig {
  uint32_t train_timesteps = 100;
  uint32_t inference_steps = 100;
  bool clip_sample = true;
  double clip_sample_range = 1.0;
  double position_beta_start = 1e-4;
  double position_beta_end = 0.02;
  double rotation_beta_start = 1e-4;
  double rotation_beta_end = 0.02;
  // Fixed in format 1.0 and checked at load: prediction_type "epsilon",
  // variance_type "fixed_small", position "scaled_linear", rotation
  // "squaredcos_cap_v2".
};

struct PolicyConfig {
  Architecture architecture = Architecture::kImagine2Act;
  uint32_t embedding_dim = 120;
  uint32_t num_heads = 8;
  uint32_t nhist = 3;
  uint32_t num_cameras = 2;
  uint32_t image_height = 256;
  uint32_t image_width = 256;
  bool use_instruction = true;
  uint32_t instruction_tokens = 53;
  uint32_t instruction_dim = 512;
  uint32_t fps_factor = 5;
  QuaternionOrder quaternion_order = QuaternionOrder::kXyzw;
  bool relative = false;

  std::array<uint32_t, 4> backbone_layers = {3, 4, 6, 3};
  uint32_t backbone_width = 64;
  std::array<float, 3> rgb_mean = {0.48145466f, 0.4578275f, 0.40821073f};
  std::array<float, 3> rgb_std = {0.26862954f, 0.26130258f, 0.27577711f};

  uint32_t vl_attention_layers = 2;
  uint32_t gripper_context_layers = 3;
  uint32_t lang_attention_layers = 1;
  uint32_t cross_attn_layers = 2;
  uint32_t self_attn_layers = 4;
  uint32_t rotation_self_attn_layers = 2;
  uint32_t position_self_attn_layers = 2;

  std::array<double, 3> bounds_min = {0, 0, 0};
  std::array<double, 3> bounds_max = {1, 1, 1};
  double bounds_buffer = 0.04;
  std::string bounds_source;

  DiffusionConfig diffusion;

  std::string exporter_version;
  std::string source_name;
  std::string source_sha256;

  bool has_transformation_token() const { return architecture != Architecture::kDiffuserActor; }
  bool has_vector_token() const {
    return architecture == Architecture::kImagine2ActVectorToken || architecture == Architecture::kImagine2ActGoalAnchor;
  }
  bool has_goal_anchors() const { return architecture == Architecture::kImagine2ActGoalAnchor; }
  uint32_t head_dim() const { return embedding_dim / num_heads; }
  // Context tokens per camera = (H/8) * (W/8): the FPN level res3.
  uint32_t tokens_per_camera() const { return (image_height / 8) * (image_width / 8); }
};

// The paper's evaluation settings (F 120, 8 heads, RN50 width 64, 2 cameras,
// 256x256) and the reduced-width `small` set of the golden data (width 8).
PolicyConfig paper_config();
PolicyConfig small_config();

// Range and consistency checks; the message names the field.
Status validate_config(const PolicyConfig& config);

}  // namespace i2a::model_format
