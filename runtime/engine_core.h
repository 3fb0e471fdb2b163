// Internal state of an Engine: dimensions, the arena plan and the stage
// functions (backbone_stage.cpp, encoder_stage.cpp, head_stage.cpp). Not a
// public header: the API is policy_engine.h.
//
// Arena phases: 0 = per-image backbone/FPN, 1 = encoder + per-inference
// hoisting, 2 = the denoising loop. A buffer live in [p0, p1] may share bytes
// with any buffer not live in an overlapping interval.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "model_format/policy_file.h"
#include "runtime/arena.h"
#include "runtime/attention_layers.h"
#include "runtime/model_weights.h"
#include "runtime/nn_ops.h"
#include "runtime/policy_engine.h"
#include "runtime/pose_convert.h"
#include "runtime/tensor_observer.h"
#include "runtime/worker_pool.h"

namespace i2a::runtime {

struct Dims {
  int64_t B = 1, L = 1;  // planned maxima
  int64_t F = 0, heads = 0, hd = 0, nhist = 0, ncam = 0, H = 0, W = 0;
  int64_t h8 = 0, w8 = 0, P = 0, N = 0;  // res3 grid, tokens per camera, all tokens
  int64_t tok = 0, idim = 0;             // instruction tokens, feature size
  int64_t nfps = 0, S = 0;               // FPS tokens; self-attention tokens L + nfps (max)
  int64_t nanchor = 0;                   // goal anchors: nhist for the goal-anchor variant, else 0
  int64_t grip_tokens = 0;               // nhist (+1 with the transformation token)
  int64_t T = 0, steps = 0, step_ratio = 1;
  int64_t width = 0;                     // backbone stem width
  int64_t max_act = 0, max_cols = 0;     // backbone buffer sizes (floats)
  bool instr = false, token = false, vector_token = false, goal_anchor = false;
};

struct Buffers {
  // Permanent.
  float* packed = nullptr;
  uint16_t* packed_bf16 = nullptr;  // opt-in bf16 mode only (bf16_weights.h)
  float* time_table = nullptr;  // T x F: time_emb MLP of every timestep
  // Phase 0.
  float* img = nullptr;
  float* act[5] = {};
  float* cols = nullptr;
  float* res3 = nullptr;
  float* res4 = nullptr;
  float* res5 = nullptr;
  float* fpn_a = nullptr;
  float* fpn_b = nullptr;
  float* fpn_out = nullptr;
  float* pcd_norm = nullptr;
  float* pcd_small = nullptr;
  // Phases 0-1.
  float* context = nullptr;    // B x N x 3
  float* ctx_feats = nullptr;  // B x N x F
  // Phase 1.
  float* instr = nullptr;       // B x tok x F
  float* ctx_cos = nullptr;     // B x N x F
  float* ctx_sin = nullptr;
  float* grip_internal = nullptr;  // B x nhist x 9
  float* grip_cos = nullptr;       // B x nhist x F
  float* grip_sin = nullptr;
  float* adaln_grip = nullptr;  // B x grip_tokens x F

  int64_t* fps_idx = nullptr;   // B x nfps
  double* fps_dist = nullptr;   // N
  float* e_x = nullptr;         // encoder scratch: N x F each (e_h: N x 4F, e_kv: max(N, tok) x 2F)
  float* e_q = nullptr;
  float* e_o = nullptr;
  float* e_a = nullptr;
  float* e_qin = nullptr;
  float* e_h = nullptr;
  float* e_kv = nullptr;
  // Phases 1-2.
  float* fps_feats = nullptr;  // B x nfps x F
  float* anchor_xyz = nullptr;  // B x nanchor x 3 (the goal-anchor variant; read by every step)
  float* sa_cos = nullptr;     // B x S x F (rows 0..L-1 rewritten every step)
  float* sa_sin = nullptr;
  float* lang_kv = nullptr;    // lang layers x B x tok x 2F
  float* cross_kv = nullptr;   // cross layers x B x N x 2F (encoder phase: packed into the next)
  float* cross_kv_packed = nullptr;  // cross layers x B x heads x packed k | v (pack_heads_kv)
  float* grip_time = nullptr;  // B x F
  float* tpos = nullptr;       // L x F
  float* attn_kt[2] = {};
  float* attn_vpad[2] = {};
  float* attn_scores[2] = {};
  // Phase 2.
  float* x9 = nullptr;     // B x L x 9
  float* anchor_off = nullptr;   // L x 3 nanchor: the noisy positions' offsets to the anchors
  float* anchor_feat = nullptr;  // L x F
  float* traj = nullptr;   // B x L x F
  float* h_qin = nullptr;  // S x F each
  float* h_q = nullptr;
  float* h_kv = nullptr;   // S x 2F
  float* h_o = nullptr;
  float* h_a = nullptr;
  float* h_hid = nullptr;  // S x 4F
  float* feats = nullptr;  // S x F
  float* branch = nullptr;  // S x F
  float* tmp = nullptr;     // max(S x F, B x L x 10)
  float* mod = nullptr;     // 2F
  float* time = nullptr;    // B x F
  float* silu_t = nullptr;  // F
  // The position branch's own scratch when the two output branches run one
  // per core (threads == 2; else unused): as h_* / mod / small_*.
  float* h2_qin = nullptr;
  float* h2_q = nullptr;
  float* h2_kv = nullptr;
  float* h2_o = nullptr;
  float* h2_a = nullptr;
  float* h2_hid = nullptr;
  float* mod2 = nullptr;
  float* small_c = nullptr;
  float* small_d = nullptr;
  float* small_a = nullptr;  // L x F
  float* small_b = nullptr;  // L x F
  float* pos = nullptr;      // B x L x 3 (sampler state)
  float* rot = nullptr;      // B x L x 6
  float* x0_pos = nullptr;
  float* x0_rot = nullptr;
  float* z_pos = nullptr;
  float* z_rot = nullptr;
  float* eps = nullptr;      // B x L x 10
  float* final_internal = nullptr;  // B x L x 10
  float* dump_row = nullptr;  // 2F (observer only)
  // Permanent: the static-camera cache, per (b, cam >= 1): last inputs and
  // the token rows they produced, and a validity flag.
  float* cache_rgb = nullptr;    // B x (ncam-1) x 3HW
  float* cache_pcd = nullptr;
  float* cache_feats = nullptr;  // B x (ncam-1) x P x F
  float* cache_xyz = nullptr;    // B x (ncam-1) x P x 3
  int32_t* cache_valid = nullptr;  // B x (ncam-1)
};

struct EngineCore {
  std::unique_ptr<model_format::PolicyFile> policy;
  EngineOptions options;
  Dims d;
  ModelWeights w;
  WorkspaceBounds bounds;
  std::unique_ptr<Arena> arena;
  std::unique_ptr<WorkerPool> pool;
  // A copy of the kernel table taken at prepare: the packed weights are laid
  // out for its GEMM, so a later init_kernels_for() elsewhere cannot change it.
  std::unique_ptr<kernels::KernelTable> table;
  const kernels::KernelTable* kernels = nullptr;
  Buffers buf;
  Bf16Weights bf16;  // set when options.head_precision == kBf16
  ArenaReport report;
  InferenceTiming timing;
  std::vector<double> step_ms;   // d.steps, sized at prepare
  std::vector<double> image_ms;  // B x ncam, sized at prepare
  bool prepared = false;

  OpContext ctx(Precision p) const { return OpContext{kernels, pool.get(), p}; }
  AttentionScratch attn_scratch() const {
    AttentionScratch s;
    for (int i = 0; i < 2; ++i) {
      s.kt[i] = buf.attn_kt[i];
      s.vpad[i] = buf.attn_vpad[i];
      s.scores[i] = buf.attn_scores[i];
    }
    return s;
  }
};

// Emits one observer event (no-op for observer == nullptr).
void emit(TensorObserver* obs, const char* name, std::initializer_list<int64_t> shape, int64_t offset,
          const float* data, int64_t count);
void emit_i64(TensorObserver* obs, const char* name, std::initializer_list<int64_t> shape, int64_t offset,
              const int64_t* data, int64_t count);

// Stage functions; B and L are the actual sizes of this inference.
void compute_backbone_sizes(Dims* d);
void run_image(EngineCore& core, const float* rgb, const float* pcd, int64_t b, int64_t cam, int64_t B,
               TensorObserver* obs);
// Static-camera cache: true if (b, cam)'s token rows were restored from the
// previous call (inputs bit-identical); otherwise false (run_image stores them).
bool use_camera_cache(EngineCore& core, const float* rgb, const float* pcd, int64_t b, int64_t cam,
                      TensorObserver* obs);
// decisions: replayed FPS picks (validated) or nullptr for the engine's own.
void run_encoder(EngineCore& core, const PolicyInputs& in, const InjectedDecisions* decisions, int64_t B,
                 TensorObserver* obs);
void prepare_head_inputs(EngineCore& core, int64_t B, int64_t L);
void build_time_table(EngineCore& core);
// One head call for item b at timestep t: reads pos/rot, writes eps (B x L x 10).
void run_head(EngineCore& core, int64_t b, int64_t L, int64_t t);

}  // namespace i2a::runtime
