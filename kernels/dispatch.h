// The kernel function table: one entry per operation, filled once at start-up
// (init_kernels) with the variant of the selected instruction set.
//
// Every slot has a scalar reference; per-ISA variants (AVX2+FMA, AVX-512F,
// NEON) sit beside it in the family folder (kernels/gemm/packed_gemm_avx2.cpp,
// ...) with their own per-file compiler flags and replace it in the ISA's
// fill function in dispatch.cpp. The default is the best ISA that is built
// and supported by the CPU; I2A_ISA=scalar|avx2|avx512|neon forces one (tests
// and benchmarks use it to compare variants). A forced ISA that is not built
// or not supported by the CPU is an error, never a silent fallback.
//
// Threading contract: every kernel computes a caller-given sub-range of its
// output and nothing else, with a per-element sequence of float operations
// that does not depend on the range; callers split work across threads by
// output rows/columns, so results are bit-identical for any thread count.
#pragma once

#include <cstdint>

#include "common/status.h"
#include "kernels/attention/fused_attention.h"
#include "kernels/attention/softmax.h"
#include "kernels/attention/softmax_exp.h"
#include "kernels/attention/rotary.h"
#include "kernels/conv2d/conv2d.h"
#include "kernels/conv2d/conv_gemm.h"
#include "kernels/gemm/gemm.h"
#include "kernels/gemm/packed_gemm.h"
#include "kernels/gemm/packed_gemm_bf16.h"
#include "kernels/norm/layernorm.h"
#include "kernels/resize/bilinear.h"

namespace i2a::kernels {

enum class Isa : uint8_t { kScalar, kAvx2, kAvx512, kNeon };
const char* isa_name(Isa isa);

struct KernelTable {
  Isa isa = Isa::kScalar;
  GemmFn gemm_f32 = nullptr;         // float accumulation (hot path of the head)
  GemmFn gemm_f32_acc64 = nullptr;   // double accumulation (backbone convolutions)
  GemmFn gemm_f32_fma_k256 = nullptr;  // the reference BLAS's order (encoder attention: feeds FPS)
  // The same fma_k256 contract on a packed B: `gemm_packed` for Linear
  // weights and attention scores (wide panels), `gemm_packed_narrow` for
  // outputs of at most its NR columns per panel (attention values, head dim 15).
  PackedGemm gemm_packed;
  PackedGemm gemm_packed_narrow;
  // Backbone / FPN convolutions by implicit GEMM (float32 path, conv_gemm.h).
  ConvGemm conv_implicit;
  // Opt-in bf16 Linear layers (packed_gemm_bf16.h): set only with the
  // avx512 table on a CPU with avx512_bf16, else fn == nullptr (the mode is
  // refused by name). No default path uses it.
  PackedGemmBf16 gemm_packed_bf16;
  // The same mode on AMX-BF16 tiles where CPUID reports them (within a
  // stated bound of gemm_packed_bf16, not bit-equal); usable only after
  // amx_bf16_permitted() returned true.
  PackedGemmBf16 gemm_packed_bf16_amx;
  Im2colFn im2col = nullptr;
  AvgPoolFn avgpool = nullptr;
  LayerNormFn layernorm = nullptr;
  SoftmaxFn softmax_rows = nullptr;
  SoftmaxExpFn softmax_exp_rows = nullptr;  // the head's attention (softmax_exp.h)
  // The head's attention in one pass, the same bits as the unfused
  // softmax_exp path (fused_attention.h).
  FusedAttention attention_fused;
  RotaryFn rotary_apply = nullptr;
  BilinearFn bilinear_resize = nullptr;
};

// Selects the ISA (from `I2A_ISA` when set, else the best one built and
// supported) and fills the table. Idempotent; call before any inference
// (Engine::load does). Not thread-safe against concurrent first calls.
Status init_kernels();
// Fills the table for an explicit ISA (tests); error if not available.
Status init_kernels_for(Isa isa);
// The table; init_kernels() must have succeeded.
const KernelTable& kernel_table();

// The CPU (and OS) can run AVX512-BF16 (VDPBF16PS); false off x86.
bool cpu_has_avx512_bf16();
// CPUID reports AMX-TILE and AMX-BF16; false off x86. Using the tiles also
// needs the OS's grant (amx_bf16_permitted() in packed_gemm_bf16.h).
bool cpu_has_amx_bf16();

// Built into this binary / built and supported by this CPU (and its OS).
bool isa_built(Isa isa);
bool isa_supported(Isa isa);
// The best supported ISA (what init_kernels picks without I2A_ISA).
Isa best_isa();

// Parses "scalar", "avx2", "avx512", "neon".
Result<Isa> parse_isa(const char* name);

}  // namespace i2a::kernels
