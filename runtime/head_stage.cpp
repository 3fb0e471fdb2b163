// The denoising head (policy doc §8) for one batch item and one timestep.
// Reads the sampler state (pos, rot), writes eps[b] = [eps_pos 3, eps_rot 6,
// openness logit 1] per trajectory row. Float-accumulating GEMMs.
#include <cstring>

#include "runtime/engine_core.h"
#include "runtime/position_code.h"

namespace i2a::runtime {
namespace {

LayerScratch head_scratch(const EngineCore& core) {
  const Buffers& b = core.buf;
  return LayerScratch{b.h_qin, b.h_q, b.h_kv, b.h_o, b.h_a, b.h_hid, core.attn_scratch()};
}

// Self-attention module over `rows` tokens in place; the last layer computes
// only the first `last_rows` outputs (the only ones read afterwards).
// With two threads and a second modulation buffer (mod2), each layer with
// its feed-forward layer runs as two handoffs (self_attention_ffw_layer_split:
// the same bits) instead of one per op.
void self_attention_module(const EngineCore& core, const OpContext& ctx, const AttnModuleW& m, float* x,
                           int64_t rows, int64_t last_rows, RotaryCodes codes, const LayerScratch& sc, float* mod,
                           float* mod2 = nullptr) {
  const Dims& d = core.d;
  const Buffers& buf = core.buf;
  const bool split = mod2 != nullptr && layer_split_applies(ctx, d.heads, d.F);
  for (size_t i = 0; i < m.attn.size(); ++i) {
    const int64_t out_rows = i + 1 == m.attn.size() ? last_rows : rows;
    if (split) {
      linear(ctx, m.attn[i].modulation, buf.silu_t, d.F, 1, mod, 2 * d.F);
      linear(ctx, m.ffw[i].modulation, buf.silu_t, d.F, 1, mod2, 2 * d.F);
      self_attention_ffw_layer_split(ctx, d.heads, d.F, m.attn[i], m.ffw[i], x, rows, out_rows, mod, mod2, codes, sc);
      continue;
    }
    linear(ctx, m.attn[i].modulation, buf.silu_t, d.F, 1, mod, 2 * d.F);
    cross_attention_layer(ctx, d.heads, d.F, m.attn[i], x, out_rows, x, rows, mod, codes, codes, nullptr, x, sc);
    linear(ctx, m.ffw[i].modulation, buf.silu_t, d.F, 1, mod, 2 * d.F);
    ffw_layer(ctx, d.F, m.ffw[i], x, out_rows, mod, x, sc);
  }
}

// Scratch of one output branch (rotation: the head's; position: its own
// when the branches run one per core).
struct BranchScratch {
  LayerScratch layer;
  float* mod;
  float* small_a;
  float* small_b;
};

void rotation_branch(const EngineCore& core, const OpContext& ctx, int64_t S, int64_t L, RotaryCodes codes,
                     const BranchScratch& s, float* eps) {
  const ModelWeights& w = core.w;
  const int64_t F = core.d.F;
  self_attention_module(core, ctx, w.rotation_attn, core.buf.branch, S, L, codes, s.layer, s.mod);
  linear(ctx, w.rotation_proj, core.buf.branch, F, L, s.small_a, F);
  linear(ctx, w.rotation_pred0, s.small_a, F, L, s.small_b, F, true);
  linear(ctx, w.rotation_pred2, s.small_b, F, L, eps + 3, 10);
}

void position_branch(const EngineCore& core, const OpContext& ctx, int64_t S, int64_t L, RotaryCodes codes,
                     const BranchScratch& s, float* eps) {
  const ModelWeights& w = core.w;
  const int64_t F = core.d.F;
  self_attention_module(core, ctx, w.position_attn, core.buf.feats, S, L, codes, s.layer, s.mod);
  linear(ctx, w.position_proj, core.buf.feats, F, L, s.small_a, F);
  linear(ctx, w.position_pred0, s.small_a, F, L, s.small_b, F, true);
  linear(ctx, w.position_pred2, s.small_b, F, L, eps, 10);
  linear(ctx, w.openess_pred0, s.small_a, F, L, s.small_b, F, true);
  linear(ctx, w.openess_pred2, s.small_b, F, L, eps + 9, 10);
}

}  // namespace

void run_head(EngineCore& core, int64_t b, int64_t L, int64_t t) {
  const Dims& d = core.d;
  Buffers& buf = core.buf;
  const ModelWeights& w = core.w;
  OpContext ctx = core.ctx(Precision::kFmaK256);
  if (!core.options.reference_head_softmax) ctx.softmax = AttentionSoftmax::kDeferred;
  ctx.fused_attention = !core.options.reference_attention;
  if (core.options.head_precision != HeadPrecision::kFp32) ctx.bf16 = &core.bf16;  // opt-in
  const LayerScratch sc = head_scratch(core);
  const int64_t F = d.F;
  const int64_t S = L + d.nfps;

  const float* pos = buf.pos + b * L * 3;
  const float* rot = buf.rot + b * L * 6;
  float* x9 = buf.x9 + b * L * 9;
  for (int64_t l = 0; l < L; ++l) {
    std::memcpy(x9 + l * 9, pos + l * 3, 3 * sizeof(float));
    std::memcpy(x9 + l * 9 + 3, rot + l * 6, 6 * sizeof(float));
  }

  // 1-2. Trajectory tokens, language attention, trajectory position code.
  linear(ctx, w.traj_encoder, x9, 9, L, buf.traj, F);
  if (d.goal_anchor) {
    // The goal-anchor variant: the noisy positions' offsets to the anchors
    // (normalised units, anchor-major) through one Linear, added.
    const float* anchors = buf.anchor_xyz + b * d.nanchor * 3;
    for (int64_t l = 0; l < L; ++l)
      for (int64_t i = 0; i < d.nanchor; ++i)
        for (int a = 0; a < 3; ++a) buf.anchor_off[(l * d.nanchor + i) * 3 + a] = anchors[i * 3 + a] - pos[l * 3 + a];
    linear(ctx, w.goal_anchor_encoder, buf.anchor_off, 3 * d.nanchor, L, buf.anchor_feat, F);
    add(buf.traj, buf.anchor_feat, L * F, buf.traj);
  }
  for (size_t l = 0; l < w.traj_lang.size(); ++l)
    parallel_layer(ctx, d.heads, F, w.traj_lang[l], buf.traj, L, nullptr, d.tok, buf.tpos,
                   buf.lang_kv + (static_cast<int64_t>(l) * d.B + b) * d.tok * 2 * F, sc);
  add(buf.traj, buf.tpos, L * F, buf.traj);

  // 3. Conditioning: time MLP (precomputed per t) + gripper MLP (per inference).
  add(buf.time_table + t * F, buf.grip_time + b * F, F, buf.time + b * F);
  silu(buf.time + b * F, F, buf.silu_t);

  // 4. Rotary codes of the noisy positions: rows 0..L-1 of the token codes.
  float* sa_cos = buf.sa_cos + b * d.S * F;
  float* sa_sin = buf.sa_sin + b * d.S * F;
  rotary3d(pos, 3, L, F, sa_cos, sa_sin);
  const RotaryCodes traj_codes{sa_cos, sa_sin};

  // 5. Cross-attention to all context tokens (K/V hoisted and packed per head).
  PackedHeadsKV cross_kv = packed_heads_kv_layout(*ctx.k, d.heads, d.N, F);
  for (size_t i = 0; i < w.cross_attn.attn.size(); ++i) {
    cross_kv.data = buf.cross_kv_packed +
                    (static_cast<int64_t>(i) * d.B + b) * d.heads * (cross_kv.k_floats + cross_kv.v_floats);
    linear(ctx, w.cross_attn.attn[i].modulation, buf.silu_t, F, 1, buf.mod, 2 * F);
    cross_attention_layer(ctx, d.heads, F, w.cross_attn.attn[i], buf.traj, L, nullptr, d.N, buf.mod, traj_codes,
                          RotaryCodes{}, &cross_kv, buf.traj, sc);
    linear(ctx, w.cross_attn.ffw[i].modulation, buf.silu_t, F, 1, buf.mod, 2 * F);
    ffw_layer(ctx, F, w.cross_attn.ffw[i], buf.traj, L, buf.mod, buf.traj, sc);
  }

  // 6. Shared self-attention over [trajectory, sampled context].
  std::memcpy(buf.feats, buf.traj, static_cast<size_t>(L * F) * sizeof(float));
  std::memcpy(buf.feats + L * F, buf.fps_feats + b * d.nfps * F, static_cast<size_t>(d.nfps * F) * sizeof(float));
  const RotaryCodes codes{sa_cos, sa_sin};
  // buf.mod2 (two threads only) is the position branch's, free until step 7.
  self_attention_module(core, ctx, w.self_attn, buf.feats, S, S, codes, sc, buf.mod, buf.mod2);

  // 7. The two output branches (rotation on a copy: the position branch
  // consumes feats). With two threads each branch runs whole on one core
  // (one handoff instead of one per op); every op's arithmetic does not
  // depend on the thread count, so the bits are the same.
  float* eps = buf.eps + b * L * 10;
  std::memcpy(buf.branch, buf.feats, static_cast<size_t>(S * F) * sizeof(float));
  const BranchScratch shared{sc, buf.mod, buf.small_a, buf.small_b};
  if (core.pool != nullptr && core.pool->threads() == 2) {
    OpContext single = ctx;
    single.pool = nullptr;
    LayerScratch pos_layer{buf.h2_qin, buf.h2_q, buf.h2_kv, buf.h2_o, buf.h2_a, buf.h2_hid, {}};
    LayerScratch rot_layer = sc;
    for (int i = 0; i < 2; ++i) {  // single-threaded attention uses slot 0: give each branch its own
      rot_layer.attn.kt[i] = buf.attn_kt[0];
      rot_layer.attn.vpad[i] = buf.attn_vpad[0];
      rot_layer.attn.scores[i] = buf.attn_scores[0];
      pos_layer.attn.kt[i] = buf.attn_kt[1];
      pos_layer.attn.vpad[i] = buf.attn_vpad[1];
      pos_layer.attn.scores[i] = buf.attn_scores[1];
    }
    const BranchScratch rot1{rot_layer, buf.mod, buf.small_a, buf.small_b};
    const BranchScratch pos1{pos_layer, buf.mod2, buf.small_c, buf.small_d};
    auto task = [&](int part, int) {
      if (part == 0) {
        rotation_branch(core, single, S, L, codes, rot1, eps);
      } else {
        position_branch(core, single, S, L, codes, pos1, eps);
      }
    };
    core.pool->run(task);
  } else {
    rotation_branch(core, ctx, S, L, codes, shared, eps);
    position_branch(core, ctx, S, L, codes, shared, eps);
  }
}

}  // namespace i2a::runtime
