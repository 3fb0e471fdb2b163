// Per-image visual encoder (policy doc §3.1 and §4): CLIP normalisation,
// ModifiedResNet (BN folded), FPN level res3, workspace normalisation and
// bilinear resizing of the point image. Writes the image's rows of
// ctx_feats (B x N x F) and context (B x N x 3). Convolutions: float32
// implicit GEMM, or with EngineOptions::exact_backbone double-accumulating
// GEMMs (these features decide farthest point sampling).
#include <algorithm>
#include <cstring>

#include "runtime/engine_core.h"

namespace i2a::runtime {
namespace {

// Nearest-neighbour x2 upsampling added onto `dst` (F x 2h x 2w): the FPN's
// top-down path, dst = lateral + upsample(top).
void add_upsampled(const float* top, int64_t channels, int64_t h, int64_t w, float* dst) {
  const int64_t h2 = 2 * h, w2 = 2 * w;
  for (int64_t c = 0; c < channels; ++c)
    for (int64_t y = 0; y < h2; ++y)
      for (int64_t x = 0; x < w2; ++x) {
        float& v = dst[(c * h2 + y) * w2 + x];
        v = v + top[(c * h + y / 2) * w + x / 2];
      }
}

void add_relu(float* y, const float* z, int64_t n) {
  for (int64_t i = 0; i < n; ++i) {
    const float v = y[i] + z[i];
    y[i] = v < 0.0f ? 0.0f : v;
  }
}

}  // namespace

namespace {

struct CacheSlot {
  float *rgb, *pcd, *feats, *xyz;
  int32_t* valid;
};

bool cache_slot(EngineCore& core, int64_t b, int64_t cam, CacheSlot* slot) {
  const Dims& d = core.d;
  if (!core.options.cache_static_cameras || cam == 0) return false;
  const int64_t i = b * (d.ncam - 1) + (cam - 1);
  const int64_t hw3 = 3 * d.H * d.W;
  *slot = CacheSlot{core.buf.cache_rgb + i * hw3, core.buf.cache_pcd + i * hw3, core.buf.cache_feats + i * d.P * d.F,
                    core.buf.cache_xyz + i * d.P * 3, core.buf.cache_valid + i};
  return true;
}

}  // namespace

bool use_camera_cache(EngineCore& core, const float* rgb, const float* pcd, int64_t b, int64_t cam,
                      TensorObserver* obs) {
  CacheSlot slot;
  if (obs != nullptr || !cache_slot(core, b, cam, &slot) || *slot.valid == 0) return false;
  const Dims& d = core.d;
  const size_t bytes = static_cast<size_t>(3 * d.H * d.W) * sizeof(float);
  if (std::memcmp(slot.rgb, rgb, bytes) != 0 || std::memcmp(slot.pcd, pcd, bytes) != 0) return false;
  std::memcpy(core.buf.ctx_feats + (b * d.N + cam * d.P) * d.F, slot.feats, static_cast<size_t>(d.P * d.F) * sizeof(float));
  std::memcpy(core.buf.context + (b * d.N + cam * d.P) * 3, slot.xyz, static_cast<size_t>(d.P * 3) * sizeof(float));
  return true;
}

void compute_backbone_sizes(Dims* d) {
  const int64_t w = d->width;
  const int64_t h2 = d->H / 2, w2 = d->W / 2;
  int64_t act = std::max(w / 2, w) * h2 * w2;
  int64_t cols = std::max<int64_t>(3, w / 2) * 9 * h2 * w2;
  int64_t h = d->H / 4, wd = d->W / 4, inplanes = w;
  for (int stage = 0; stage < 4; ++stage) {
    const int64_t planes = w << stage;
    const int64_t s = stage == 0 ? 1 : 2;
    const int64_t ho = h / s, wo = wd / s;
    act = std::max({act, inplanes * h * wd, planes * h * wd, planes * 4 * ho * wo});
    cols = std::max(cols, planes * 9 * h * wd);
    h = ho;
    wd = wo;
    inplanes = planes * 4;
  }
  cols = std::max(cols, d->F * 9 * d->P);
  d->max_act = act;
  d->max_cols = cols;
}

void run_image(EngineCore& core, const float* rgb, const float* pcd, int64_t b, int64_t cam, int64_t B,
               TensorObserver* obs) {
  const Dims& d = core.d;
  Buffers& buf = core.buf;
  const model_format::PolicyConfig& cfg = core.policy->config();
  const OpContext ctx = core.ctx(core.options.exact_backbone ? Precision::kAcc64 : Precision::kFmaK256);
  const int64_t hw = d.H * d.W;
  const int64_t image = b * d.ncam + cam;

  for (int64_t c = 0; c < 3; ++c) {
    const float mean = cfg.rgb_mean[static_cast<size_t>(c)], stdv = cfg.rgb_std[static_cast<size_t>(c)];
    for (int64_t i = 0; i < hw; ++i) buf.img[c * hw + i] = (rgb[c * hw + i] - mean) / stdv;
  }
  emit(obs, "rgb_normalized", {B, d.ncam, 3, d.H, d.W}, image * 3 * hw, buf.img, 3 * hw);

  const ModelWeights& w = core.w;
  int64_t h = d.H / 2, wd = d.W / 2;
  conv2d(ctx, w.stem1, buf.img, d.H, d.W, 2, 1, buf.cols, buf.act[0], true);
  conv2d(ctx, w.stem2, buf.act[0], h, wd, 1, 1, buf.cols, buf.act[1], true);
  conv2d(ctx, w.stem3, buf.act[1], h, wd, 1, 1, buf.cols, buf.act[2], true);
  if (cam == 0) emit(obs, "backbone_res1_cam0", {B, d.width, h, wd}, b * d.width * h * wd, buf.act[2], d.width * h * wd);
  avgpool(ctx, buf.act[2], d.width, h, wd, 2, buf.act[0]);
  h /= 2;
  wd /= 2;

  float* cur = buf.act[0];
  int64_t cin = d.width;
  size_t block_index = 0;
  for (int stage = 0; stage < 4; ++stage) {
    const int64_t planes = d.width << stage;
    const uint32_t nblocks = cfg.backbone_layers[static_cast<size_t>(stage)];
    for (uint32_t blk = 0; blk < nblocks; ++blk) {
      const BottleneckW& bw = w.blocks[block_index++];
      float* free_bufs[4];
      int n = 0;
      for (float* a : buf.act)
        if (a != cur && n < 4) free_bufs[n++] = a;
      float* t1 = free_bufs[0];
      float* t2 = free_bufs[1];
      float* t2p = free_bufs[2];
      float* out = free_bufs[3];
      const bool last = blk + 1 == nblocks;
      if (last && stage == 1) out = buf.res3;
      if (last && stage == 2) out = buf.res4;
      if (last && stage == 3) out = buf.res5;
      const int64_t s = bw.stride;
      const int64_t ho = h / s, wo = wd / s;
      conv2d(ctx, bw.conv1, cur, h, wd, 1, 0, buf.cols, t1, true);
      conv2d(ctx, bw.conv2, t1, h, wd, 1, 1, buf.cols, t2, true);
      const float* mid = t2;
      if (s > 1) {
        avgpool(ctx, t2, planes, h, wd, s, t2p);
        mid = t2p;
      }
      conv2d(ctx, bw.conv3, mid, ho, wo, 1, 0, buf.cols, out, false);
      const float* identity = cur;
      if (bw.has_downsample) {
        const float* sc_in = cur;
        if (s > 1) {
          avgpool(ctx, cur, cin, h, wd, s, t1);
          sc_in = t1;
        }
        conv2d(ctx, bw.downsample, sc_in, ho, wo, 1, 0, buf.cols, t2, false);
        identity = t2;
      }
      add_relu(out, identity, planes * 4 * ho * wo);
      cur = out;
      cin = planes * 4;
      h = ho;
      wd = wo;
    }
    if (cam == 0) {
      static const char* kNames[4] = {"backbone_res2_cam0", "backbone_res3_cam0", "backbone_res4_cam0",
                                      "backbone_res5_cam0"};
      emit(obs, kNames[stage], {B, cin, h, wd}, b * cin * h * wd, cur, cin * h * wd);
    }
  }

  // FPN, level res3 only: inner4 -> (+) inner3 -> (+) inner2 -> 3x3 layer block.
  const int64_t h32 = d.H / 32, w32 = d.W / 32, h16 = d.H / 16, w16 = d.W / 16;
  conv2d(ctx, w.fpn_inner4, buf.res5, h32, w32, 1, 0, buf.cols, buf.fpn_a, false);
  conv2d(ctx, w.fpn_inner3, buf.res4, h16, w16, 1, 0, buf.cols, buf.fpn_b, false);
  add_upsampled(buf.fpn_a, d.F, h32, w32, buf.fpn_b);
  conv2d(ctx, w.fpn_inner2, buf.res3, d.h8, d.w8, 1, 0, buf.cols, buf.fpn_out, false);
  add_upsampled(buf.fpn_b, d.F, h16, w16, buf.fpn_out);
  conv2d(ctx, w.fpn_layer2, buf.fpn_out, d.h8, d.w8, 1, 1, buf.cols, buf.fpn_a, false);
  emit(obs, "fpn_res3", {B, d.ncam, d.F, d.h8, d.w8}, image * d.F * d.P, buf.fpn_a, d.F * d.P);

  float* feats = buf.ctx_feats + (b * d.N + cam * d.P) * d.F;
  for (int64_t p = 0; p < d.P; ++p)
    for (int64_t f = 0; f < d.F; ++f) feats[p * d.F + f] = buf.fpn_a[f * d.P + p];

  // Point image: normalise every pixel, then resize to the res3 grid.
  for (int64_t c = 0; c < 3; ++c)
    for (int64_t i = 0; i < hw; ++i)
      buf.pcd_norm[c * hw + i] = normalise_coordinate(pcd[c * hw + i], core.bounds, static_cast<int>(c));
  core.kernels->bilinear_resize(buf.pcd_norm, d.H, d.W, buf.pcd_small, d.h8, d.w8, 0, 3);
  float* ctx_xyz = buf.context + (b * d.N + cam * d.P) * 3;
  for (int64_t p = 0; p < d.P; ++p)
    for (int64_t c = 0; c < 3; ++c) ctx_xyz[p * 3 + c] = buf.pcd_small[c * d.P + p];

  CacheSlot slot;
  if (cache_slot(core, b, cam, &slot)) {
    const size_t bytes = static_cast<size_t>(hw * 3) * sizeof(float);
    std::memcpy(slot.rgb, rgb, bytes);
    std::memcpy(slot.pcd, pcd, bytes);
    std::memcpy(slot.feats, feats, static_cast<size_t>(d.P * d.F) * sizeof(float));
    std::memcpy(slot.xyz, ctx_xyz, static_cast<size_t>(d.P * 3) * sizeof(float));
    *slot.valid = 1;
  }
}

}  // namespace i2a::runtime
