// Engine phases (policy_engine.h): load, prepare (bind, plan, allocate,
// precompute), infer (validate, encode, denoise, convert).
#include "runtime/policy_engine.h"

#include <algorithm>
#include <chrono>
#include <cstring>

#include "runtime/bf16_weights.h"
#include "runtime/ddim_sampler.h"
#include "runtime/ddpm_sampler.h"
#include "runtime/engine_core.h"
#include "runtime/philox_normal.h"

namespace i2a::runtime {

namespace {

// One trained DDPM update of the sampler state (pos, rot) from the gathered
// eps (buf.tmp), with the step's noise (injected or drawn, draw 2k+1 / 2k+2).
void ddpm_update(EngineCore& core, const NoiseSource& noise, int64_t k, int64_t t, int64_t prev_t, int64_t B,
                 int64_t L, bool clip, float clip_range) {
  Buffers& buf = core.buf;
  const DdpmCoefficients cp = ddpm_coefficients(core.w.position_alphas_cumprod, t, prev_t);
  const DdpmCoefficients cr = ddpm_coefficients(core.w.rotation_alphas_cumprod, t, prev_t);
  if (t > 0) {
    if (noise.injected != nullptr) {
      std::memcpy(buf.z_pos, noise.injected->pos_steps.data.data() + k * B * L * 3,
                  static_cast<size_t>(B * L * 3) * sizeof(float));
      std::memcpy(buf.z_rot, noise.injected->rot_steps.data.data() + k * B * L * 6,
                  static_cast<size_t>(B * L * 6) * sizeof(float));
    } else {
      for (int64_t b = 0; b < B; ++b) {
        fill_normals(noise.seed, static_cast<uint32_t>(2 * k + 1), static_cast<uint32_t>(b), buf.z_pos + b * L * 3, L * 3);
        fill_normals(noise.seed, static_cast<uint32_t>(2 * k + 2), static_cast<uint32_t>(b), buf.z_rot + b * L * 6, L * 6);
      }
    }
  }
  ddpm_step(cp, clip, clip_range, buf.pos, buf.tmp, buf.z_pos, B * L * 3, buf.x0_pos, buf.pos);
  ddpm_step(cr, clip, clip_range, buf.rot, buf.tmp + B * L * 3, buf.z_rot, B * L * 6, buf.x0_rot, buf.rot);
}

}  // namespace

struct Engine::Impl {
  EngineCore core;
};

Engine::Engine() : impl_(std::make_unique<Impl>()) {}
Engine::~Engine() = default;

const model_format::PolicyConfig& Engine::config() const { return impl_->core.policy->config(); }
const ArenaReport& Engine::arena_report() const { return impl_->core.report; }
const InferenceTiming& Engine::last_timing() const { return impl_->core.timing; }
std::span<const double> Engine::last_step_times() const { return impl_->core.step_ms; }
std::span<const double> Engine::last_image_times() const {
  return std::span<const double>(impl_->core.image_ms).first(static_cast<size_t>(impl_->core.timing.images_computed));
}
bool Engine::prepared() const { return impl_->core.prepared; }

Result<std::unique_ptr<Engine>> Engine::load(const std::string& policy_path) {
  auto file = model_format::PolicyFile::open(policy_path);
  if (!file.is_ok()) return file.status();
  return from_policy(std::move(file.value()));
}

Result<std::unique_ptr<Engine>> Engine::from_policy(std::unique_ptr<model_format::PolicyFile> policy) {
  const model_format::PolicyConfig& c = policy->config();
  // What runtime 1.0 can execute, beyond what the file format checks.
  if (c.relative) return Status::error("policy: relative actions (model.relative = true) are not supported");
  if (c.embedding_dim % 6 != 0 || c.embedding_dim > 6144 || c.embedding_dim % c.num_heads != 0) {
    return Status::error("policy: model.embedding_dim " + std::to_string(c.embedding_dim) +
                         " must be a multiple of 6 and of model.num_heads, at most 6144");
  }
  if (c.image_height % 32 != 0 || c.image_width % 32 != 0 || c.num_cameras < 1) {
    return Status::error("policy: image size must be a multiple of 32 and cameras >= 1");
  }
  if (c.diffusion.inference_steps == 0 || c.diffusion.train_timesteps % c.diffusion.inference_steps != 0) {
    return Status::error("policy: diffusion.inference_steps must divide diffusion.train_timesteps");
  }
  std::unique_ptr<Engine> engine(new Engine());
  engine->impl_->core.policy = std::move(policy);
  return engine;
}

Status Engine::prepare(const EngineOptions& options) {
  EngineCore fresh;  // built completely before it replaces the current state
  fresh.policy = std::move(impl_->core.policy);
  auto restore = [&] { impl_->core.policy = std::move(fresh.policy); };
  EngineCore& core = fresh;
  if (options.max_batch < 1 || options.max_traj_len < 1) {
    restore();
    return Status::error("prepare: max_batch and max_traj_len must be >= 1");
  }
  {
    Status st = kernels::init_kernels();
    if (!st.is_ok()) {
      restore();
      return st;
    }
  }
  core.table = std::make_unique<kernels::KernelTable>(kernels::kernel_table());
  core.kernels = core.table.get();
  const bool bf16 = options.head_precision != HeadPrecision::kFp32;
  kernels::PackedGemmBf16 bf16_kernel;
  if (bf16) {
    auto chosen = select_bf16_kernel(*core.kernels, options.head_precision);
    if (!chosen.is_ok()) {
      restore();
      return chosen.status().with_context("prepare: ");
    }
    bf16_kernel = chosen.value();
  }
  core.options = options;
  const model_format::PolicyConfig& c = core.policy->config();

  Dims& d = core.d;
  d.B = options.max_batch;
  d.L = options.max_traj_len;
  d.F = c.embedding_dim;
  d.heads = c.num_heads;
  d.hd = d.F / d.heads;
  d.nhist = c.nhist;
  d.ncam = c.num_cameras;
  d.H = c.image_height;
  d.W = c.image_width;
  d.h8 = d.H / 8;
  d.w8 = d.W / 8;
  d.P = d.h8 * d.w8;
  d.N = d.ncam * d.P;
  d.instr = c.use_instruction;
  d.token = c.has_transformation_token();
  d.vector_token = c.has_vector_token();
  d.goal_anchor = c.has_goal_anchors();
  d.tok = d.instr ? c.instruction_tokens : 0;
  d.idim = c.instruction_dim;
  d.nfps = std::max<int64_t>(d.N / c.fps_factor, 1);
  d.nanchor = d.goal_anchor ? d.nhist : 0;
  d.S = d.L + d.nfps;
  d.grip_tokens = d.nhist + (d.token ? 1 : 0);
  d.T = c.diffusion.train_timesteps;
  d.steps = c.diffusion.inference_steps;
  if (options.sampler == SamplerMode::kDdim) {
    Status st = check_ddim_steps(options.ddim_steps, d.T);
    if (!st.is_ok()) {
      restore();
      return st.with_context("prepare: ");
    }
    d.steps = options.ddim_steps;
  } else if (options.ddim_steps != 0) {
    restore();
    return Status::error("prepare: ddim_steps " + std::to_string(options.ddim_steps) +
                         " is set but the sampler is ddpm (choose SamplerMode::kDdim)");
  }
  d.step_ratio = d.T / d.steps;
  d.width = c.backbone_width;
  compute_backbone_sizes(&d);
  core.bounds = make_bounds(c.bounds_min, c.bounds_max);

  WeightBinder binder(*core.policy, core.kernels->gemm_packed.nr);
  {
    Status st = binder.bind(&core.w);
    if (!st.is_ok()) {
      restore();
      return st;
    }
  }

  // Plan.
  ArenaPlanner planner;
  struct Slot {
    BufferId id;
    void** target;
  };
  std::vector<Slot> slots;
  const auto req = [&](auto** target, const char* name, int64_t elements, int p0, int p1) {
    using T = std::remove_pointer_t<std::remove_reference_t<decltype(target)>>;
    const size_t bytes = static_cast<size_t>(std::max<int64_t>(elements, 1)) * sizeof(std::remove_pointer_t<T>);
    slots.push_back({planner.request(name, bytes, p0, p1), reinterpret_cast<void**>(target)});
  };
  Buffers& b = core.buf;
  const int64_t F = d.F, B = d.B, L = d.L, N = d.N, S = d.S;
  req(&b.packed, "packed_weights", binder.packed_floats(), 0, 2);
  req(&b.time_table, "time_table", d.T * F, 0, 2);
  req(&b.packed_bf16, "packed_weights_bf16", bf16 ? 2 * binder.packed_floats() : 0, 0, 2);
  req(&b.img, "image", 3 * d.H * d.W, 0, 0);
  for (int i = 0; i < 5; ++i) req(&b.act[i], "backbone_act", d.max_act, 0, 0);
  req(&b.cols, options.exact_backbone ? "im2col" : "conv_panels",
      options.exact_backbone ? d.max_cols : conv_scratch_floats(*core.kernels), 0, 0);
  req(&b.res3, "res3", 8 * d.width * d.P, 0, 0);
  req(&b.res4, "res4", 16 * d.width * d.P / 4, 0, 0);
  req(&b.res5, "res5", 32 * d.width * d.P / 16, 0, 0);
  req(&b.fpn_a, "fpn_a", F * d.P, 0, 0);
  req(&b.fpn_b, "fpn_b", F * d.P, 0, 0);
  req(&b.fpn_out, "fpn_out", F * d.P, 0, 0);
  req(&b.pcd_norm, "pcd_norm", 3 * d.H * d.W, 0, 0);
  req(&b.pcd_small, "pcd_small", 3 * d.P, 0, 0);
  req(&b.context, "context", B * N * 3, 0, 1);
  req(&b.ctx_feats, "context_feats", B * N * F, 0, 1);
  req(&b.instr, "instr_feats", B * d.tok * F, 1, 1);
  req(&b.ctx_cos, "context_cos", B * N * F, 1, 1);
  req(&b.ctx_sin, "context_sin", B * N * F, 1, 1);
  req(&b.grip_internal, "gripper_internal", B * d.nhist * 9, 1, 1);
  req(&b.grip_cos, "gripper_cos", B * d.nhist * F, 1, 1);
  req(&b.grip_sin, "gripper_sin", B * d.nhist * F, 1, 1);
  req(&b.adaln_grip, "adaln_gripper_feats", B * d.grip_tokens * F, 1, 1);

  req(&b.fps_idx, "fps_indices", B * d.nfps, 1, 1);
  req(&b.fps_dist, "fps_distances", N, 1, 1);
  const int64_t enc_rows = std::max<int64_t>({N, d.tok, 12, d.nhist});
  req(&b.e_x, "enc_x", enc_rows * F, 1, 1);
  req(&b.e_q, "enc_q", enc_rows * F, 1, 1);
  req(&b.e_o, "enc_o", enc_rows * F, 1, 1);
  req(&b.e_a, "enc_a", enc_rows * F, 1, 1);
  req(&b.e_qin, "enc_qin", enc_rows * F, 1, 1);
  req(&b.e_h, "enc_hidden", enc_rows * 4 * F, 1, 1);
  req(&b.e_kv, "enc_kv", enc_rows * 2 * F, 1, 1);
  req(&b.fps_feats, "fps_feats", B * d.nfps * F, 1, 2);
  req(&b.anchor_xyz, "goal_anchor_xyz", B * d.nanchor * 3, 1, 2);
  req(&b.sa_cos, "token_cos", B * S * F, 1, 2);
  req(&b.sa_sin, "token_sin", B * S * F, 1, 2);
  req(&b.lang_kv, "lang_kv", static_cast<int64_t>(core.w.traj_lang.size()) * B * d.tok * 2 * F, 1, 2);
  const int64_t cross_layers = static_cast<int64_t>(core.w.cross_attn.attn.size());
  req(&b.cross_kv, "cross_kv", cross_layers * B * N * 2 * F, 1, 1);
  const PackedHeadsKV cross_packed = packed_heads_kv_layout(*core.kernels, d.heads, N, F);
  req(&b.cross_kv_packed, "cross_kv_packed", cross_layers * B * d.heads * (cross_packed.k_floats + cross_packed.v_floats),
      1, 2);
  req(&b.grip_time, "gripper_time", B * F, 1, 2);
  req(&b.tpos, "traj_pos", L * F, 1, 2);
  const int64_t max_k = std::max({N, S, d.tok});
  const int64_t max_scores = std::max({N * std::max<int64_t>(d.tok, 1), d.nhist * N, L * N, S * S});
  const int64_t max_q = std::max({N, S, d.tok, d.nhist, L});
  const AttentionScratchSize as = attention_scratch_size(*core.kernels, d.hd, max_k, max_scores, max_q);
  const int slots_attn = options.threads == 2 ? 2 : 1;
  for (int i = 0; i < slots_attn; ++i) {
    req(&b.attn_kt[i], "attn_kt", as.kt, 1, 2);
    req(&b.attn_vpad[i], "attn_vpad", as.vpad, 1, 2);
    req(&b.attn_scores[i], "attn_scores", as.scores, 1, 2);
  }
  const int64_t head_rows = std::max(S, d.T);
  req(&b.x9, "x9", B * L * 9, 2, 2);
  req(&b.anchor_off, "goal_anchor_offsets", L * 3 * d.nanchor, 2, 2);
  req(&b.anchor_feat, "goal_anchor_features", L * F * (d.nanchor > 0 ? 1 : 0), 2, 2);
  req(&b.traj, "traj", L * F, 2, 2);
  req(&b.h_qin, "head_qin", head_rows * F, 2, 2);
  req(&b.h_q, "head_q", head_rows * F, 2, 2);
  req(&b.h_kv, "head_kv", S * 2 * F, 2, 2);
  req(&b.h_o, "head_o", S * F, 2, 2);
  req(&b.h_a, "head_a", head_rows * F, 2, 2);
  req(&b.h_hid, "head_hidden", S * 4 * F, 2, 2);
  req(&b.feats, "head_feats", S * F, 2, 2);
  req(&b.branch, "head_branch", S * F, 2, 2);
  req(&b.tmp, "head_tmp", std::max(S * F, B * L * 10), 2, 2);  // also the sampler's eps split and x_T draw
  req(&b.mod, "adaln_mod", 2 * F, 2, 2);
  req(&b.time, "time", B * F, 2, 2);
  req(&b.silu_t, "silu_time", F, 2, 2);
  if (options.threads == 2) {
    req(&b.h2_qin, "head2_qin", S * F, 2, 2);
    req(&b.h2_q, "head2_q", S * F, 2, 2);
    req(&b.h2_kv, "head2_kv", S * 2 * F, 2, 2);
    req(&b.h2_o, "head2_o", S * F, 2, 2);
    req(&b.h2_a, "head2_a", S * F, 2, 2);
    req(&b.h2_hid, "head2_hidden", S * 4 * F, 2, 2);
    req(&b.mod2, "adaln_mod2", 2 * F, 2, 2);
    req(&b.small_c, "small_c", L * F, 2, 2);
    req(&b.small_d, "small_d", L * F, 2, 2);
  }
  req(&b.small_a, "small_a", L * F, 2, 2);
  req(&b.small_b, "small_b", L * F, 2, 2);
  req(&b.pos, "sample_pos", B * L * 3, 2, 2);
  req(&b.rot, "sample_rot", B * L * 6, 2, 2);
  req(&b.x0_pos, "x0_pos", B * L * 3, 2, 2);
  req(&b.x0_rot, "x0_rot", B * L * 6, 2, 2);
  req(&b.z_pos, "noise_pos", B * L * 3, 2, 2);
  req(&b.z_rot, "noise_rot", B * L * 6, 2, 2);
  req(&b.eps, "eps", B * L * 10, 2, 2);
  req(&b.final_internal, "final_internal", B * L * 10, 2, 2);
  req(&b.dump_row, "dump_row", 2 * F, 0, 2);
  const int64_t cached = options.cache_static_cameras ? B * (d.ncam - 1) : 0;
  req(&b.cache_rgb, "camera_cache_rgb", cached * 3 * d.H * d.W, 0, 2);
  req(&b.cache_pcd, "camera_cache_pcd", cached * 3 * d.H * d.W, 0, 2);
  req(&b.cache_feats, "camera_cache_feats", cached * d.P * F, 0, 2);
  req(&b.cache_xyz, "camera_cache_xyz", cached * d.P * 3, 0, 2);
  req(&b.cache_valid, "camera_cache_valid", cached, 0, 2);
  const size_t total = planner.plan();
  {
    Status st = planner.check_no_live_overlap();
    if (!st.is_ok()) {
      restore();
      return st;
    }
  }
  auto arena = Arena::create(total);
  if (!arena.is_ok()) {
    restore();
    return arena.status();
  }
  core.arena = std::move(arena.value());
  for (const Slot& s : slots) *s.target = core.arena->base() + planner.offset(s.id);
  if (slots_attn == 1) {
    b.attn_kt[1] = b.attn_kt[0];
    b.attn_vpad[1] = b.attn_vpad[0];
    b.attn_scores[1] = b.attn_scores[0];
  }
  core.report.total_bytes = core.arena->size();
  core.report.packed_weight_bytes = align_up(static_cast<size_t>(binder.packed_floats()) * 4) + align_up(static_cast<size_t>(d.T * F) * 4);
  core.report.activation_bytes = total - core.report.packed_weight_bytes;
  core.report.buffers = planner.requests().size();

  auto pool = WorkerPool::create(options.threads);
  if (!pool.is_ok()) {
    restore();
    return pool.status();
  }
  core.pool = std::move(pool.value());
  binder.pack(b.packed);
  if (bf16) {
    pack_head_weights_bf16(core.w, b.packed, binder.packed_floats(), core.kernels->gemm_packed.nr, b.packed_bf16);
    core.bf16 = Bf16Weights{b.packed, b.packed_bf16, bf16_kernel};
    core.report.packed_weight_bytes += align_up(static_cast<size_t>(binder.packed_floats()) * 4);
    core.report.activation_bytes = total - core.report.packed_weight_bytes;
  }
  build_time_table(core);
  core.step_ms.assign(static_cast<size_t>(d.steps), 0.0);
  core.image_ms.assign(static_cast<size_t>(d.B * d.ncam), 0.0);
  core.prepared = true;
  impl_->core = std::move(fresh);
  return Status::ok();
}

Status Engine::infer(const PolicyInputs& in, const NoiseSource& noise, std::span<float> out, TensorObserver* obs) {
  EngineCore& core = impl_->core;
  if (!core.prepared) return Status::error("infer: the engine is not prepared (call prepare() first)");
  const model_format::PolicyConfig& c = core.policy->config();
  I2A_RETURN_IF_ERROR(validate_inputs(c, core.options, in, noise));
  const Dims& d = core.d;
  Buffers& buf = core.buf;
  const int64_t B = in.rgb.dim(0), L = in.traj_len;
  if (static_cast<int64_t>(out.size()) != B * L * 8) {
    return Status::error("output: expected " + std::to_string(B * L * 8) + " floats for (B, L, 8) = (" +
                         std::to_string(B) + ", " + std::to_string(L) + ", 8), got " + std::to_string(out.size()));
  }

  using Clock = std::chrono::steady_clock;
  const auto ms = [](Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double, std::milli>(b - a).count();
  };
  const Clock::time_point t_start = Clock::now();
  double worst_step = 0;

  // Encoder.
  const int64_t image = 3 * d.H * d.W;
  int64_t from_cache = 0, computed = 0;
  double images_ms = 0;
  for (int64_t b = 0; b < B; ++b)
    for (int64_t cam = 0; cam < d.ncam; ++cam) {
      const int64_t off = (b * d.ncam + cam) * image;
      if (use_camera_cache(core, in.rgb.data.data() + off, in.pcd.data.data() + off, b, cam, obs)) {
        ++from_cache;
      } else {
        const Clock::time_point t_image = Clock::now();
        run_image(core, in.rgb.data.data() + off, in.pcd.data.data() + off, b, cam, B, obs);
        const double t = ms(t_image, Clock::now());
        core.image_ms[static_cast<size_t>(computed++)] = t;
        images_ms += t;
      }
    }
  run_encoder(core, in, noise.decisions, B, obs);
  prepare_head_inputs(core, B, L);

  // Initial sample x_T (B, L, 9), split into the sampler's pos / rot state.
  for (int64_t b = 0; b < B; ++b) {
    const float* src = nullptr;
    if (noise.injected != nullptr) {
      src = noise.injected->init.data.data() + b * L * 9;
    } else {
      fill_normals(noise.seed, 0, static_cast<uint32_t>(b), buf.tmp, L * 9);
      src = buf.tmp;
    }
    for (int64_t l = 0; l < L; ++l) {
      std::memcpy(buf.pos + (b * L + l) * 3, src + l * 9, 3 * sizeof(float));
      std::memcpy(buf.rot + (b * L + l) * 6, src + l * 9 + 3, 6 * sizeof(float));
    }
  }

  const Clock::time_point t_encoded = Clock::now();
  const bool clip = c.diffusion.clip_sample;
  const float clip_range = static_cast<float>(c.diffusion.clip_sample_range);
  const bool ddim = core.options.sampler == SamplerMode::kDdim;  // opt-in: no per-step noise
  for (int64_t k = 0; k < d.steps; ++k) {
    const Clock::time_point t_step = Clock::now();
    const int64_t t = (d.steps - 1 - k) * d.step_ratio;
    const int64_t prev_t = t - d.step_ratio;
    for (int64_t b = 0; b < B; ++b) run_head(core, b, L, t);
    if (obs != nullptr) {
      for (int64_t b = 0; b < B; ++b) {
        emit_i64(obs, "steps_timestep", {d.steps, B}, k * B + b, &t, 1);
        emit(obs, "steps_trajectory_in", {d.steps, B, L, 9}, (k * B + b) * L * 9, buf.x9 + b * L * 9, L * 9);
      }
      emit(obs, "steps_eps", {d.steps, B, L, 10}, k * B * L * 10, buf.eps, B * L * 10);
    }
    // eps is (B, L, 10): gather the position / rotation parts.
    for (int64_t r = 0; r < B * L; ++r) {
      std::memcpy(buf.tmp + r * 3, buf.eps + r * 10, 3 * sizeof(float));
      std::memcpy(buf.tmp + B * L * 3 + r * 6, buf.eps + r * 10 + 3, 6 * sizeof(float));
    }
    if (ddim) {
      const DdimCoefficients cp = ddim_coefficients(core.w.position_alphas_cumprod, t, prev_t);
      const DdimCoefficients cr = ddim_coefficients(core.w.rotation_alphas_cumprod, t, prev_t);
      ddim_step(cp, clip, clip_range, buf.pos, buf.tmp, B * L * 3, buf.x0_pos, buf.pos);
      ddim_step(cr, clip, clip_range, buf.rot, buf.tmp + B * L * 3, B * L * 6, buf.x0_rot, buf.rot);
    } else {
      ddpm_update(core, noise, k, t, prev_t, B, L, clip, clip_range);
    }
    emit(obs, "steps_x0_pos", {d.steps, B, L, 3}, k * B * L * 3, buf.x0_pos, B * L * 3);
    emit(obs, "steps_x0_rot", {d.steps, B, L, 6}, k * B * L * 6, buf.x0_rot, B * L * 6);
    emit(obs, "steps_prev_pos", {d.steps, B, L, 3}, k * B * L * 3, buf.pos, B * L * 3);
    emit(obs, "steps_prev_rot", {d.steps, B, L, 6}, k * B * L * 6, buf.rot, B * L * 6);
    const double step_time = ms(t_step, Clock::now());
    core.step_ms[static_cast<size_t>(k)] = step_time;
    worst_step = std::max(worst_step, step_time);
  }
  const Clock::time_point t_denoised = Clock::now();

  const bool xyzw = c.quaternion_order == model_format::QuaternionOrder::kXyzw;
  for (int64_t r = 0; r < B * L; ++r) {
    float* fi = buf.final_internal + r * 10;
    std::memcpy(fi, buf.pos + r * 3, 3 * sizeof(float));
    std::memcpy(fi + 3, buf.rot + r * 6, 6 * sizeof(float));
    fi[9] = buf.eps[r * 10 + 9];
  }
  emit(obs, "trajectory_final_internal", {B, L, 10}, 0, buf.final_internal, B * L * 10);
  for (int64_t r = 0; r < B * L; ++r) {
    const float* fi = buf.final_internal + r * 10;
    internal_to_pose(fi, core.bounds, xyzw, out.data() + r * 8);
    out[static_cast<size_t>(r * 8 + 7)] = sigmoid(fi[9]);
  }
  emit(obs, "output_trajectory", {B, L, 8}, 0, out.data(), B * L * 8);
  core.timing.encoder_ms = ms(t_start, t_encoded);
  core.timing.denoise_ms = ms(t_encoded, t_denoised);
  core.timing.worst_step_ms = worst_step;
  core.timing.total_ms = ms(t_start, Clock::now());
  core.timing.cameras_from_cache = from_cache;
  core.timing.images_ms = images_ms;
  core.timing.images_computed = computed;
  return Status::ok();
}

}  // namespace i2a::runtime
