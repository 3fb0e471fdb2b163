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
void self_attention_module(const EngineCore& core, const OpContext& ctx, const AttnModuleW& m, float* x,
                           int64_t rows, int64_t last_rows, RotaryCodes codes, const LayerScratch& sc) {
  const Dims& d = core.d;
  const Buffers& buf = core.buf;
  for (size_t i = 0; i < m.attn.size(); ++i) {
    const int64_t out_rows = i + 1 == m.attn.size() ? last_rows : rows;
    linear(ctx, m.attn[i].modulation, buf.silu_t, d.F, 1, buf.mod, 2 * d.F);
    cross_attention_layer(ctx, d.heads, d.F, m.attn[i], x, out_rows, x, rows, buf.mod, codes, codes, nullptr, x, sc);
    linear(ctx, m.ffw[i].modulation, buf.silu_t, d.F, 1, buf.mod, 2 * d.F);
    ffw_layer(ctx, d.F, m.ffw[i], x, out_rows, buf.mod, x, sc);
  }
}

}  // namespace

void run_head(EngineCore& core, int64_t b, int64_t L, int64_t t) {
  const Dims& d = core.d;
  Buffers& buf = core.buf;
  const ModelWeights& w = core.w;
  const OpContext ctx = core.ctx(Precision::kFmaK256);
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

  // 5. Cross-attention to all context tokens (K/V hoisted).
  for (size_t i = 0; i < w.cross_attn.attn.size(); ++i) {
    linear(ctx, w.cross_attn.attn[i].modulation, buf.silu_t, F, 1, buf.mod, 2 * F);
    cross_attention_layer(ctx, d.heads, F, w.cross_attn.attn[i], buf.traj, L, nullptr, d.N, buf.mod, traj_codes,
                          RotaryCodes{}, buf.cross_kv + (static_cast<int64_t>(i) * d.B + b) * d.N * 2 * F,
                          buf.traj, sc);
    linear(ctx, w.cross_attn.ffw[i].modulation, buf.silu_t, F, 1, buf.mod, 2 * F);
    ffw_layer(ctx, F, w.cross_attn.ffw[i], buf.traj, L, buf.mod, buf.traj, sc);
  }

  // 6. Shared self-attention over [trajectory, sampled context].
  std::memcpy(buf.feats, buf.traj, static_cast<size_t>(L * F) * sizeof(float));
  std::memcpy(buf.feats + L * F, buf.fps_feats + b * d.nfps * F, static_cast<size_t>(d.nfps * F) * sizeof(float));
  const RotaryCodes codes{sa_cos, sa_sin};
  self_attention_module(core, ctx, w.self_attn, buf.feats, S, S, codes, sc);

  float* eps = buf.eps + b * L * 10;
  // 7a. Rotation branch (on a copy; the position branch consumes feats).
  std::memcpy(buf.branch, buf.feats, static_cast<size_t>(S * F) * sizeof(float));
  self_attention_module(core, ctx, w.rotation_attn, buf.branch, S, L, codes, sc);
  linear(ctx, w.rotation_proj, buf.branch, F, L, buf.small_a, F);
  linear(ctx, w.rotation_pred0, buf.small_a, F, L, buf.small_b, F, true);
  linear(ctx, w.rotation_pred2, buf.small_b, F, L, eps + 3, 10);
  // 7b. Position branch and openness.
  self_attention_module(core, ctx, w.position_attn, buf.feats, S, L, codes, sc);
  linear(ctx, w.position_proj, buf.feats, F, L, buf.small_a, F);
  linear(ctx, w.position_pred0, buf.small_a, F, L, buf.small_b, F, true);
  linear(ctx, w.position_pred2, buf.small_b, F, L, eps, 10);
  linear(ctx, w.openess_pred0, buf.small_a, F, L, buf.small_b, F, true);
  linear(ctx, w.openess_pred2, buf.small_b, F, L, eps + 9, 10);
}

}  // namespace i2a::runtime
