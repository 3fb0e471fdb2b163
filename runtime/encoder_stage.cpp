// Encoder stages after the images (policy doc §3.2, §5, §7): instruction
// projection, vision-language attention, gripper-history encoding, farthest
// point sampling and the transformation token; then the per-inference
// hoisting for the head (language and context K/V, gripper time embedding,
// trajectory position code) and the input-independent time table.
#include <cstring>

#include "runtime/engine_core.h"
#include "runtime/farthest_point_sampling.h"
#include "runtime/position_code.h"

namespace i2a::runtime {
namespace {

LayerScratch encoder_scratch(const EngineCore& core) {
  const Buffers& b = core.buf;
  return LayerScratch{b.e_qin, b.e_q, b.e_kv, b.e_o, b.e_a, b.e_h, core.attn_scratch()};
}

// The goal-anchor variant (model_format: kImagine2ActGoalAnchor, SPEC.md
// §3 item 6): anchor i = T_obj applied to history position i, with this
// variant's gt_matrix about the world origin: h = the normalised history
// xyz un-normalised, a_j = ((R_j0 h_0 + R_j1 h_1) + R_j2 h_2) + t_j in
// float32 (as the reference adds it), normalised again. Every denoising
// step reads them (head_stage.cpp).
void goal_anchors(EngineCore& core, const PolicyInputs& in, int64_t B, int64_t b, TensorObserver* obs) {
  const Dims& d = core.d;
  Buffers& buf = core.buf;
  const float* g = in.gt_matrix.data.data() + b * 16;
  float* xyz = buf.anchor_xyz + b * d.nanchor * 3;
  for (int64_t i = 0; i < d.nanchor; ++i) {
    const float* hn = buf.grip_internal + (b * d.nhist + i) * 9;
    float h[3];
    for (int a = 0; a < 3; ++a) h[a] = unnormalise_coordinate(hn[a], core.bounds, a);
    for (int j = 0; j < 3; ++j) {
      const float moved = (g[j * 4 + 0] * h[0] + g[j * 4 + 1] * h[1]) + g[j * 4 + 2] * h[2];
      xyz[i * 3 + j] = normalise_coordinate(moved + g[j * 4 + 3], core.bounds, j);
    }
  }
  emit(obs, "goal_anchor_xyz", {B, d.nanchor, 3}, b * d.nanchor * 3, xyz, d.nanchor * 3);
}

}  // namespace

void emit(TensorObserver* obs, const char* name, std::initializer_list<int64_t> shape, int64_t offset,
          const float* data, int64_t count) {
  if (obs == nullptr) return;
  TensorEvent e;
  e.name = name;
  e.full_shape = std::span<const int64_t>(shape.begin(), shape.size());
  e.offset = offset;
  e.f32 = data;
  e.count = count;
  obs->on_tensor(e);
}

void emit_i64(TensorObserver* obs, const char* name, std::initializer_list<int64_t> shape, int64_t offset,
              const int64_t* data, int64_t count) {
  if (obs == nullptr) return;
  TensorEvent e;
  e.name = name;
  e.full_shape = std::span<const int64_t>(shape.begin(), shape.size());
  e.offset = offset;
  e.i64 = data;
  e.count = count;
  obs->on_tensor(e);
}

void run_encoder(EngineCore& core, const PolicyInputs& in, const InjectedDecisions* decisions, int64_t B,
                 TensorObserver* obs) {
  const Dims& d = core.d;
  Buffers& buf = core.buf;
  const ModelWeights& w = core.w;
  const OpContext ctx = core.ctx(Precision::kFmaK256);
  const LayerScratch sc = encoder_scratch(core);
  const int64_t F = d.F;
  const bool xyzw = core.policy->config().quaternion_order == model_format::QuaternionOrder::kXyzw;

  emit(obs, "context_feats_pre_vl", {B, d.N, F}, 0, buf.ctx_feats, B * d.N * F);
  emit(obs, "context", {B, d.N, 3}, 0, buf.context, B * d.N * 3);

  if (d.instr) {
    linear(ctx, w.instruction_encoder, in.instruction.data.data(), d.idim, B * d.tok, buf.instr, F);
    emit(obs, "instr_feats", {B, d.tok, F}, 0, buf.instr, B * d.tok * F);
    for (int64_t b = 0; b < B; ++b) {
      float* feats = buf.ctx_feats + b * d.N * F;
      const float* instr = buf.instr + b * d.tok * F;
      for (const ParallelLayerW& layer : w.vl_attention)
        parallel_layer(ctx, d.heads, F, layer, feats, d.N, instr, d.tok, nullptr, nullptr, sc);
    }
  }
  emit(obs, "context_feats", {B, d.N, F}, 0, buf.ctx_feats, B * d.N * F);

  rotary3d(buf.context, 3, B * d.N, F, buf.ctx_cos, buf.ctx_sin);

  // Gripper history: learned queries attend to the context (no AdaLN).
  const int64_t gdim = in.curr_gripper.dim(2);
  for (int64_t b = 0; b < B; ++b)
    for (int64_t i = 0; i < d.nhist; ++i)
      gripper_to_internal(in.curr_gripper.data.data() + (b * d.nhist + i) * gdim, core.bounds, xyzw,
                          buf.grip_internal + (b * d.nhist + i) * 9);
  emit(obs, "curr_gripper_internal", {B, d.nhist, 9}, 0, buf.grip_internal, B * d.nhist * 9);
  rotary3d(buf.grip_internal, 9, B * d.nhist, F, buf.grip_cos, buf.grip_sin);
  for (int64_t b = 0; b < B; ++b) {
    std::memcpy(buf.e_x, w.curr_gripper_embed, static_cast<size_t>(d.nhist * F) * sizeof(float));
    const RotaryCodes q_codes{buf.grip_cos + b * d.nhist * F, buf.grip_sin + b * d.nhist * F};
    const RotaryCodes k_codes{buf.ctx_cos + b * d.N * F, buf.ctx_sin + b * d.N * F};
    const float* feats = buf.ctx_feats + b * d.N * F;
    for (size_t i = 0; i < w.gripper_context.attn.size(); ++i) {
      cross_attention_layer(ctx, d.heads, F, w.gripper_context.attn[i], buf.e_x, d.nhist, feats, d.N, nullptr,
                            q_codes, k_codes, nullptr, buf.e_x, sc);
      ffw_layer(ctx, F, w.gripper_context.ffw[i], buf.e_x, d.nhist, nullptr, buf.e_x, sc);
    }
    float* dst = buf.adaln_grip + b * d.grip_tokens * F;
    std::memcpy(dst, buf.e_x, static_cast<size_t>(d.nhist * F) * sizeof(float));
    emit(obs, "gripper_feats", {B, d.nhist, F}, b * d.nhist * F, dst, d.nhist * F);
  }

  // Farthest point sampling over the context features.
  for (int64_t b = 0; b < B; ++b) {
    int64_t* idx = buf.fps_idx + b * d.nfps;
    const float* feats = buf.ctx_feats + b * d.N * F;
    if (decisions != nullptr) {  // validated: (B, nfps), each in [0, N)
      std::memcpy(idx, decisions->fps_indices.data() + b * d.nfps, static_cast<size_t>(d.nfps) * sizeof(int64_t));
    } else {
      farthest_point_sample(feats, d.N, F, d.nfps, buf.fps_dist, idx);
    }
    for (int64_t i = 0; i < d.nfps; ++i)
      std::memcpy(buf.fps_feats + (b * d.nfps + i) * F, feats + idx[i] * F, static_cast<size_t>(F) * sizeof(float));
    emit_i64(obs, "fps_indices", {B, d.nfps}, b * d.nfps, idx, d.nfps);
    if (obs != nullptr) {
      for (int64_t i = 0; i < d.nfps; ++i) {
        emit(obs, "fps_feats", {d.nfps, B, F}, (i * B + b) * F, buf.fps_feats + (b * d.nfps + i) * F, F);
        const float* c = buf.ctx_cos + (b * d.N + idx[i]) * F;
        const float* s = buf.ctx_sin + (b * d.N + idx[i]) * F;
        for (int64_t f = 0; f < F; ++f) {
          buf.dump_row[2 * f] = c[f];
          buf.dump_row[2 * f + 1] = s[f];
        }
        emit(obs, "fps_pos", {B, d.nfps, F, 2}, (b * d.nfps + i) * F * 2, buf.dump_row, 2 * F);
      }
    }
  }

  // Transformation token: 12 scalars of T_obj -> 12 tokens -> 1 token.
  if (d.token) {
    for (int64_t b = 0; b < B; ++b) {
      const float* g = in.gt_matrix.data.data() + b * 16;
      float v[12];
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) v[i * 3 + j] = g[i * 4 + j];
      for (int i = 0; i < 3; ++i) v[9 + i] = g[i * 4 + 3];
      linear(ctx, w.transform_enc0, v, 1, 12, buf.e_q, F, /*relu=*/true);
      linear(ctx, w.transform_enc2, buf.e_q, F, 12, buf.e_o, F);
      for (int64_t f = 0; f < F; ++f)
        for (int64_t i = 0; i < 12; ++i) buf.e_a[f * 12 + i] = buf.e_o[i * F + f];
      float* token = buf.adaln_grip + (b * d.grip_tokens + d.nhist) * F;
      linear(ctx, w.transform_len_agg, buf.e_a, 12, F, token, 1);
      if (d.vector_token) {
        // This project's variant: all 12 numbers through one MLP (the
        // translation in decimetres), added to the official token.
        for (int i = 9; i < 12; ++i) v[i] *= model_format::kVectorTokenTranslationScale;
        linear(ctx, w.transform_vec0, v, 12, 1, buf.e_q, F, /*relu=*/true);
        linear(ctx, w.transform_vec2, buf.e_q, F, 1, buf.e_o, F);
        for (int64_t f = 0; f < F; ++f) token[f] = token[f] + buf.e_o[f];
      }
      if (d.goal_anchor) goal_anchors(core, in, B, b, obs);
    }
  }
  emit(obs, "adaln_gripper_feats", {B, d.grip_tokens, F}, 0, buf.adaln_grip, B * d.grip_tokens * F);
}

void prepare_head_inputs(EngineCore& core, int64_t B, int64_t L) {
  const Dims& d = core.d;
  Buffers& buf = core.buf;
  const ModelWeights& w = core.w;
  const OpContext ctx = core.ctx(Precision::kFmaK256);
  const int64_t F = d.F;
  for (int64_t b = 0; b < B; ++b) {
    for (size_t l = 0; l < w.traj_lang.size(); ++l)
      project_kv(ctx, F, w.traj_lang[l].mha, buf.instr + b * d.tok * F, d.tok, RotaryCodes{},
                 buf.lang_kv + (static_cast<int64_t>(l) * d.B + b) * d.tok * 2 * F);
    const RotaryCodes k_codes{buf.ctx_cos + b * d.N * F, buf.ctx_sin + b * d.N * F};
    // The head's cross-attention reads these keys and values in every
    // denoising step: pack them per head once here (the same floats
    // attention() would pack per call).
    const PackedHeadsKV layout = packed_heads_kv_layout(*ctx.k, d.heads, d.N, F);
    for (size_t l = 0; l < w.cross_attn.attn.size(); ++l) {
      float* kv = buf.cross_kv + (static_cast<int64_t>(l) * d.B + b) * d.N * 2 * F;
      project_kv(ctx, F, w.cross_attn.attn[l].mha, buf.ctx_feats + b * d.N * F, d.N, k_codes, kv);
      pack_heads_kv(ctx, d.heads, d.N, F, kv, 2 * F, kv + F, 2 * F,
                    buf.cross_kv_packed + (static_cast<int64_t>(l) * d.B + b) * d.heads *
                                              (layout.k_floats + layout.v_floats));
    }
    // Rotary codes of the self-attention tokens: rows L.. are the sampled
    // context points (fixed for the whole inference).
    float* sc = buf.sa_cos + b * d.S * F;
    float* ss = buf.sa_sin + b * d.S * F;
    for (int64_t i = 0; i < d.nfps; ++i) {
      const int64_t src = (b * d.N + buf.fps_idx[b * d.nfps + i]) * F;
      std::memcpy(sc + (L + i) * F, buf.ctx_cos + src, static_cast<size_t>(F) * sizeof(float));
      std::memcpy(ss + (L + i) * F, buf.ctx_sin + src, static_cast<size_t>(F) * sizeof(float));
    }
    linear(ctx, w.gripper_emb0, buf.adaln_grip + b * d.grip_tokens * F, d.grip_tokens * F, 1, buf.e_q, F, true);
    linear(ctx, w.gripper_emb2, buf.e_q, F, 1, buf.grip_time + b * F, F);
  }
  for (int64_t l = 0; l < L; ++l) sinusoidal_embedding(static_cast<float>(l), F, buf.tpos + l * F);
}

void build_time_table(EngineCore& core) {
  const Dims& d = core.d;
  Buffers& buf = core.buf;
  const OpContext ctx = core.ctx(Precision::kFmaK256);
  // Scratch: the head buffers are free at prepare time.
  for (int64_t t = 0; t < d.T; ++t) sinusoidal_embedding(static_cast<float>(t), d.F, buf.h_q + t * d.F);
  linear(ctx, core.w.time_emb1, buf.h_q, d.F, d.T, buf.h_a, d.F, true);
  linear(ctx, core.w.time_emb3, buf.h_a, d.F, d.T, buf.time_table, d.F);
}

}  // namespace i2a::runtime
