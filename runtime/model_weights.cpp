#include "runtime/model_weights.h"

#include "kernels/gemm/packed_gemm.h"
#include "runtime/arena.h"

namespace i2a::runtime {

using model_format::DType;
using model_format::TensorView;

namespace {

std::string shape_str(const std::vector<uint64_t>& s) {
  std::string out = "(";
  for (size_t i = 0; i < s.size(); ++i) out += (i ? ", " : "") + std::to_string(s[i]);
  return out + (s.size() == 1 ? ",)" : ")");
}

int64_t padded_floats(int64_t n) { return static_cast<int64_t>(align_up(static_cast<size_t>(n) * 4) / 4); }

}  // namespace

Result<const TensorView*> WeightBinder::tensor(const std::string& name, std::vector<uint64_t> shape) {
  const TensorView* t = file_.find(name);
  if (t == nullptr) return Status::error("policy tensor '" + name + "': missing");
  bool ok = t->dtype == DType::kF32 && t->ndim == shape.size();
  for (size_t i = 0; ok && i < shape.size(); ++i) ok = t->dims[i] == shape[i];
  if (!ok) {
    return Status::error("policy tensor '" + name + "': expected f32 " + shape_str(shape) + ", got " +
                         model_format::dtype_name(t->dtype) + " " + t->shape_string());
  }
  return t;
}

Status WeightBinder::linear(const std::string& prefix, int64_t out, int64_t in, bool bias, LinearW* w) {
  auto wt = tensor(prefix + ".weight", {static_cast<uint64_t>(out), static_cast<uint64_t>(in)});
  if (!wt.is_ok()) return wt.status();
  w->in = in;
  w->out = out;
  if (bias) {
    auto b = tensor(prefix + ".bias", {static_cast<uint64_t>(out)});
    if (!b.is_ok()) return b.status();
    w->bias = b.value()->f32();
  }
  add_job(prefix + ".weight", 0, out, in, w);
  return Status::ok();
}

void WeightBinder::add_job(const std::string& name, int64_t row_begin, int64_t rows, int64_t cols, LinearW* target) {
  PackJob job;
  job.name = name;
  job.row_begin = row_begin;
  job.rows = rows;
  job.cols = cols;
  job.offset = packed_floats_;
  job.target = target;
  packed_floats_ += padded_floats(kernels::packed_b_floats(cols, rows, nr_));
  jobs_.push_back(std::move(job));
}

Status WeightBinder::conv(const std::string& prefix, int64_t out, int64_t in, int64_t k, ConvW* w) {
  const auto u = [](int64_t v) { return static_cast<uint64_t>(v); };
  auto wt = tensor(prefix + ".weight", {u(out), u(in), u(k), u(k)});
  if (!wt.is_ok()) return wt.status();
  auto b = tensor(prefix + ".bias", {u(out)});
  if (!b.is_ok()) return b.status();
  *w = ConvW{wt.value()->f32(), b.value()->f32(), out, in, k};
  return Status::ok();
}

Status WeightBinder::norm(const std::string& prefix, int64_t f, NormW* w) {
  auto g = tensor(prefix + ".weight", {static_cast<uint64_t>(f)});
  if (!g.is_ok()) return g.status();
  auto b = tensor(prefix + ".bias", {static_cast<uint64_t>(f)});
  if (!b.is_ok()) return b.status();
  *w = NormW{g.value()->f32(), b.value()->f32()};
  return Status::ok();
}

Status WeightBinder::mha(const std::string& prefix, int64_t f, MhaW* w) {
  const auto u = [](int64_t v) { return static_cast<uint64_t>(v); };
  auto in_w = tensor(prefix + ".in_proj_weight", {u(3 * f), u(f)});
  if (!in_w.is_ok()) return in_w.status();
  auto in_b = tensor(prefix + ".in_proj_bias", {u(3 * f)});
  if (!in_b.is_ok()) return in_b.status();
  const float* bias = in_b.value()->f32();
  w->q = LinearW{nullptr, bias, f, f};
  w->kv = LinearW{nullptr, bias + f, f, 2 * f};
  add_job(prefix + ".in_proj_weight", 0, f, f, &w->q);
  add_job(prefix + ".in_proj_weight", f, 2 * f, f, &w->kv);
  return linear(prefix + ".out_proj", f, f, true, &w->out);
}

Status WeightBinder::attn_module(const std::string& prefix, int64_t f, uint32_t layers, bool adaln,
                                 AttnModuleW* m) {
  m->attn.resize(layers);
  m->ffw.resize(layers);
  for (uint32_t i = 0; i < layers; ++i) {
    const std::string p = prefix + ".attn_layers." + std::to_string(i);
    AttnLayerW& a = m->attn[i];
    I2A_RETURN_IF_ERROR(mha(p + ".multihead_attn", f, &a.mha));
    I2A_RETURN_IF_ERROR(norm(p + ".norm", f, &a.norm));
    a.adaln = adaln;
    if (adaln) I2A_RETURN_IF_ERROR(linear(p + ".adaln.modulation.1", 2 * f, f, true, &a.modulation));
  }
  for (uint32_t i = 0; i < layers; ++i) {
    const std::string p = prefix + ".ffw_layers." + std::to_string(i);
    FfwLayerW& l = m->ffw[i];
    I2A_RETURN_IF_ERROR(linear(p + ".linear1", f, f, true, &l.linear1));
    I2A_RETURN_IF_ERROR(linear(p + ".linear2", f, f, true, &l.linear2));
    I2A_RETURN_IF_ERROR(norm(p + ".norm", f, &l.norm));
    l.adaln = adaln;
    if (adaln) I2A_RETURN_IF_ERROR(linear(p + ".adaln.modulation.1", 2 * f, f, true, &l.modulation));
  }
  return Status::ok();
}

Status WeightBinder::parallel(const std::string& prefix, int64_t f, uint32_t layers, bool ffn,
                              std::vector<ParallelLayerW>* out) {
  out->resize(layers);
  for (uint32_t i = 0; i < layers; ++i) {
    const std::string p = prefix + ".layers." + std::to_string(i);
    ParallelLayerW& l = (*out)[i];
    I2A_RETURN_IF_ERROR(mha(p + ".cross_12", f, &l.mha));
    I2A_RETURN_IF_ERROR(norm(p + ".norm_12", f, &l.norm12));
    l.ffn = ffn;
    if (ffn) {
      I2A_RETURN_IF_ERROR(linear(p + ".ffn_12.0", 4 * f, f, true, &l.ffn0));
      I2A_RETURN_IF_ERROR(linear(p + ".ffn_12.3", f, 4 * f, true, &l.ffn3));
      I2A_RETURN_IF_ERROR(norm(p + ".norm_122", f, &l.norm122));
    }
  }
  return Status::ok();
}

Status WeightBinder::bind(ModelWeights* w) {
  const model_format::PolicyConfig& c = file_.config();
  const int64_t f = c.embedding_dim;
  const int64_t width = c.backbone_width;
  const std::string bb = "encoder.backbone.";
  I2A_RETURN_IF_ERROR(conv(bb + "conv1", width / 2, 3, 3, &w->stem1));
  I2A_RETURN_IF_ERROR(conv(bb + "conv2", width / 2, width / 2, 3, &w->stem2));
  I2A_RETURN_IF_ERROR(conv(bb + "conv3", width, width / 2, 3, &w->stem3));
  int64_t inplanes = width;
  for (uint32_t stage = 0; stage < 4; ++stage) {
    const int64_t planes = width << stage;
    const int64_t stride = stage == 0 ? 1 : 2;
    for (uint32_t block = 0; block < c.backbone_layers[stage]; ++block) {
      const std::string q = bb + "layer" + std::to_string(stage + 1) + "." + std::to_string(block) + ".";
      BottleneckW bw;
      bw.stride = block == 0 ? stride : 1;
      I2A_RETURN_IF_ERROR(conv(q + "conv1", planes, inplanes, 1, &bw.conv1));
      I2A_RETURN_IF_ERROR(conv(q + "conv2", planes, planes, 3, &bw.conv2));
      I2A_RETURN_IF_ERROR(conv(q + "conv3", planes * 4, planes, 1, &bw.conv3));
      bw.has_downsample = block == 0 && (stride > 1 || inplanes != planes * 4);
      if (bw.has_downsample) I2A_RETURN_IF_ERROR(conv(q + "downsample.0", planes * 4, inplanes, 1, &bw.downsample));
      w->blocks.push_back(bw);
      inplanes = planes * 4;
    }
  }
  const std::string fp = "encoder.feature_pyramid.";
  I2A_RETURN_IF_ERROR(conv(fp + "inner_blocks.2.0", f, 8 * width, 1, &w->fpn_inner2));
  I2A_RETURN_IF_ERROR(conv(fp + "inner_blocks.3.0", f, 16 * width, 1, &w->fpn_inner3));
  I2A_RETURN_IF_ERROR(conv(fp + "inner_blocks.4.0", f, 32 * width, 1, &w->fpn_inner4));
  I2A_RETURN_IF_ERROR(conv(fp + "layer_blocks.2.0", f, f, 3, &w->fpn_layer2));

  auto embed = tensor("encoder.curr_gripper_embed.weight", {c.nhist, static_cast<uint64_t>(f)});
  if (!embed.is_ok()) return embed.status();
  w->curr_gripper_embed = embed.value()->f32();
  I2A_RETURN_IF_ERROR(attn_module("encoder.gripper_context_head", f, c.gripper_context_layers, false,
                                  &w->gripper_context));
  if (c.use_instruction) {
    I2A_RETURN_IF_ERROR(linear("encoder.instruction_encoder", f, c.instruction_dim, true, &w->instruction_encoder));
    I2A_RETURN_IF_ERROR(parallel("encoder.vl_attention.0", f, c.vl_attention_layers, true, &w->vl_attention));
  }
  if (c.has_transformation_token()) {
    I2A_RETURN_IF_ERROR(linear("encoder.transform_scalar_encoder.0", f, 1, true, &w->transform_enc0));
    I2A_RETURN_IF_ERROR(linear("encoder.transform_scalar_encoder.2", f, f, true, &w->transform_enc2));
    I2A_RETURN_IF_ERROR(linear("encoder.transform_len_agg", 1, 12, true, &w->transform_len_agg));
  }
  if (c.has_vector_token()) {
    I2A_RETURN_IF_ERROR(linear("encoder.transform_vector_encoder.0", f, 12, true, &w->transform_vec0));
    I2A_RETURN_IF_ERROR(linear("encoder.transform_vector_encoder.2", f, f, true, &w->transform_vec2));
  }

  const std::string h = "prediction_head.";
  const int64_t gripper_tokens = c.nhist + (c.has_transformation_token() ? 1 : 0);
  I2A_RETURN_IF_ERROR(linear(h + "traj_encoder", f, 9, true, &w->traj_encoder));
  if (c.has_goal_anchors())
    I2A_RETURN_IF_ERROR(linear(h + "goal_anchor_encoder", f, 3 * static_cast<int64_t>(c.nhist), true, &w->goal_anchor_encoder));
  I2A_RETURN_IF_ERROR(linear(h + "time_emb.1", f, f, true, &w->time_emb1));
  I2A_RETURN_IF_ERROR(linear(h + "time_emb.3", f, f, true, &w->time_emb3));
  I2A_RETURN_IF_ERROR(linear(h + "curr_gripper_emb.0", f, gripper_tokens * f, true, &w->gripper_emb0));
  I2A_RETURN_IF_ERROR(linear(h + "curr_gripper_emb.2", f, f, true, &w->gripper_emb2));
  if (c.use_instruction) {
    I2A_RETURN_IF_ERROR(parallel(h + "traj_lang_attention.0", f, c.lang_attention_layers, false, &w->traj_lang));
  }
  I2A_RETURN_IF_ERROR(attn_module(h + "cross_attn", f, c.cross_attn_layers, true, &w->cross_attn));
  I2A_RETURN_IF_ERROR(attn_module(h + "self_attn", f, c.self_attn_layers, true, &w->self_attn));
  I2A_RETURN_IF_ERROR(linear(h + "rotation_proj", f, f, true, &w->rotation_proj));
  I2A_RETURN_IF_ERROR(attn_module(h + "rotation_self_attn", f, c.rotation_self_attn_layers, true, &w->rotation_attn));
  I2A_RETURN_IF_ERROR(linear(h + "rotation_predictor.0", f, f, true, &w->rotation_pred0));
  I2A_RETURN_IF_ERROR(linear(h + "rotation_predictor.2", 6, f, true, &w->rotation_pred2));
  I2A_RETURN_IF_ERROR(linear(h + "position_proj", f, f, true, &w->position_proj));
  I2A_RETURN_IF_ERROR(attn_module(h + "position_self_attn", f, c.position_self_attn_layers, true, &w->position_attn));
  I2A_RETURN_IF_ERROR(linear(h + "position_predictor.0", f, f, true, &w->position_pred0));
  I2A_RETURN_IF_ERROR(linear(h + "position_predictor.2", 3, f, true, &w->position_pred2));
  I2A_RETURN_IF_ERROR(linear(h + "openess_predictor.0", f, f, true, &w->openess_pred0));
  I2A_RETURN_IF_ERROR(linear(h + "openess_predictor.2", 1, f, true, &w->openess_pred2));

  const uint64_t t = c.diffusion.train_timesteps;
  auto pos = tensor("diffusion.position.alphas_cumprod", {t});
  if (!pos.is_ok()) return pos.status();
  auto rot = tensor("diffusion.rotation.alphas_cumprod", {t});
  if (!rot.is_ok()) return rot.status();
  w->position_alphas_cumprod = pos.value()->f32();
  w->rotation_alphas_cumprod = rot.value()->f32();
  return Status::ok();
}

void WeightBinder::pack(float* storage) {
  for (const PackJob& job : jobs_) {
    const float* src = file_.find(job.name)->f32() + job.row_begin * job.cols;
    float* dst = storage + job.offset;
    kernels::pack_b_from_rows(src, job.cols, job.rows, job.cols, nr_, dst);
    job.target->packed = dst;
  }
}

}  // namespace i2a::runtime
