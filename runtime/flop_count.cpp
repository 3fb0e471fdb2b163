#include "runtime/flop_count.h"

#include <algorithm>

namespace i2a::runtime {
namespace {

double conv(double cin, double cout, double k, double pixels) { return 2.0 * cin * cout * k * k * pixels; }
double gemm(double m, double n, double k) { return 2.0 * m * n * k; }

// RelativeCrossAttentionLayer + FeedforwardLayer with `q` query rows (of
// which `out` are computed in the last step), `s` keys; kv: K/V projected here.
double attn_ffw(double f, double q, double s, bool kv, bool adaln) {
  double x = gemm(q, f, f) + 2.0 * gemm(q, s, f) + gemm(q, f, f) + 2.0 * gemm(q, f, f);
  if (kv) x += gemm(s, 2 * f, f);
  if (adaln) x += 2.0 * gemm(1, 2 * f, f);
  return x;
}

}  // namespace

StageFlops count_flops(const model_format::PolicyConfig& c, int64_t B, int64_t L) {
  StageFlops out;
  const double w = c.backbone_width, f = c.embedding_dim;
  const double h2 = (c.image_height / 2.0) * (c.image_width / 2.0);
  double bb = conv(3, w / 2, 3, h2) + conv(w / 2, w / 2, 3, h2) + conv(w / 2, w, 3, h2);
  double hw = h2 / 4.0, inplanes = w;
  for (int stage = 0; stage < 4; ++stage) {
    const double planes = w * (1 << stage);
    for (uint32_t blk = 0; blk < c.backbone_layers[static_cast<size_t>(stage)]; ++blk) {
      const double s = (blk == 0 && stage > 0) ? 2.0 : 1.0;
      const double out_hw = hw / (s * s);
      bb += conv(inplanes, planes, 1, hw) + conv(planes, planes, 3, hw) + conv(planes, 4 * planes, 1, out_hw);
      if (blk == 0 && (s > 1 || inplanes != 4 * planes)) bb += conv(inplanes, 4 * planes, 1, out_hw);
      inplanes = 4 * planes;
      hw = out_hw;
    }
  }
  const double p8 = c.tokens_per_camera();
  bb += conv(32 * w, f, 1, p8 / 16) + conv(16 * w, f, 1, p8 / 4) + conv(8 * w, f, 1, p8) + conv(f, f, 3, p8);
  out.backbone_fpn = bb;

  const double n = static_cast<double>(c.num_cameras) * p8;
  const double tok = c.use_instruction ? c.instruction_tokens : 0;
  const double nh = c.nhist;
  const double nfps = std::max(1.0, static_cast<double>(static_cast<int64_t>(n) / c.fps_factor));
  const double grip_tokens = nh + (c.has_transformation_token() ? 1 : 0);
  double enc = 0;
  if (c.use_instruction) {
    enc += gemm(tok, f, c.instruction_dim);
    for (uint32_t i = 0; i < c.vl_attention_layers; ++i)
      enc += gemm(n, f, f) + gemm(tok, 2 * f, f) + 2.0 * gemm(n, tok, f) + gemm(n, f, f) + gemm(n, 4 * f, f) +
             gemm(n, f, 4 * f);
  }
  for (uint32_t i = 0; i < c.gripper_context_layers; ++i) enc += attn_ffw(f, nh, n, true, false);
  if (c.has_transformation_token()) enc += gemm(12, f, 1) + gemm(12, f, f) + gemm(f, 1, 12);
  if (c.has_vector_token()) enc += gemm(1, f, 12) + gemm(1, f, f);
  // Hoisted for the head: language and context K/V, the gripper MLP.
  enc += static_cast<double>(c.lang_attention_layers) * gemm(tok, 2 * f, f) * (c.use_instruction ? 1 : 0);
  enc += static_cast<double>(c.cross_attn_layers) * gemm(n, 2 * f, f);
  enc += gemm(1, f, grip_tokens * f) + gemm(1, f, f);
  out.encoder_rest = enc * static_cast<double>(B);

  const double l = static_cast<double>(L), s = l + nfps;
  double step = gemm(l, f, 9);
  if (c.has_goal_anchors()) step += gemm(l, f, 3 * nh);  // the anchor offsets' Linear
  if (c.use_instruction)
    step += static_cast<double>(c.lang_attention_layers) * (gemm(l, f, f) + 2.0 * gemm(l, tok, f) + gemm(l, f, f));
  for (uint32_t i = 0; i < c.cross_attn_layers; ++i) step += attn_ffw(f, l, n, false, true);
  for (uint32_t i = 0; i < c.self_attn_layers; ++i) step += attn_ffw(f, s, s, true, true);
  for (uint32_t branch = 0; branch < 2; ++branch) {
    const uint32_t layers = branch == 0 ? c.rotation_self_attn_layers : c.position_self_attn_layers;
    for (uint32_t i = 0; i < layers; ++i) step += attn_ffw(f, i + 1 == layers ? l : s, s, true, true);
    step += gemm(l, f, f) + gemm(l, f, f) + gemm(l, branch == 0 ? 6 : 3, f);
  }
  step += gemm(l, f, f) + gemm(l, 1, f);  // openness
  out.denoising_step = step * static_cast<double>(B);
  out.full_inference = out.backbone_fpn * static_cast<double>(B * c.num_cameras) + out.encoder_rest +
                       out.denoising_step * c.diffusion.inference_steps;
  return out;
}

}  // namespace i2a::runtime
