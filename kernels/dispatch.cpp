// Fills the kernel table once. Adding a variant: write kernels/<family>/*_<isa>.cpp
// with per-file flags (CMakeLists.txt), put it in fill_<isa>() here and in
// kernel_list.h (which the tests and benchmarks iterate).
#include "kernels/dispatch.h"

#include <cstdlib>
#include <cstring>
#include <string>

#if defined(__x86_64__) || defined(__i386__)
#include <cpuid.h>
#endif

namespace i2a::kernels {
namespace {

KernelTable g_table;
bool g_initialised = false;

#if defined(I2A_HAVE_FMA3_KERNELS)
bool cpu_has_fma() { return __builtin_cpu_supports("fma"); }
#endif

void fill_scalar(KernelTable* t) {
  t->isa = Isa::kScalar;
  t->gemm_f32 = gemm_f32_scalar;
  t->gemm_f32_acc64 = gemm_f32_acc64_scalar;
  // Same bits either way; the -mfma build only makes std::fma one instruction.
#if defined(I2A_HAVE_FMA3_KERNELS)
  t->gemm_f32_fma_k256 = cpu_has_fma() ? gemm_f32_fma_k256_fma3 : gemm_f32_fma_k256_scalar;
#else
  t->gemm_f32_fma_k256 = gemm_f32_fma_k256_scalar;
#endif
  t->im2col = im2col_scalar;
  t->avgpool = avgpool_scalar;
  t->layernorm = layernorm_scalar;
  t->softmax_rows = softmax_rows_scalar;
  t->softmax_exp_rows = softmax_exp_f32_fma_lanes16_scalar;
  t->attention_fused = {attention_f32_fused_softmax_exp_1row_scalar, 1};
  t->rotary_apply = rotary_apply_scalar;
  t->bilinear_resize = bilinear_resize_scalar;
  t->gemm_packed = {gemm_f32_fma_k256_packed_4x16_scalar, 16, 4};
  t->gemm_packed_narrow = {gemm_f32_fma_k256_packed_4x8_scalar, 8, 4};
  t->conv_implicit = {conv2d_f32_fma_k256_implicit_4x16_scalar, 16};
}

#if defined(I2A_HAVE_X86_KERNELS)
void fill_avx2(KernelTable* t) {
  fill_scalar(t);
  t->isa = Isa::kAvx2;
  t->gemm_f32_fma_k256 = gemm_f32_fma_k256_fma3;
  t->gemm_packed = {gemm_f32_fma_k256_packed_6x16_avx2, 16, 6};
  t->gemm_packed_narrow = {gemm_f32_fma_k256_packed_12x8_avx2, 8, 12};
  t->softmax_rows = softmax_rows_avx2;
  t->softmax_exp_rows = softmax_exp_f32_fma_lanes16_avx2;
  t->attention_fused = {attention_f32_fused_softmax_exp_8rows_avx2, 8};
  t->conv_implicit = {conv2d_f32_fma_k256_implicit_6x16_avx2, 16};
}

void fill_avx512(KernelTable* t) {
  fill_avx2(t);
  t->isa = Isa::kAvx512;
  t->gemm_packed = {gemm_f32_fma_k256_packed_12x32_avx512, 32, 12};
  t->gemm_packed_narrow = {gemm_f32_fma_k256_packed_16x16_avx512, 16, 16};
  // The opt-in bf16 mode only (never used by default paths). The AMX
  // slot is filled from CPUID alone: the tile state is asked of the OS only
  // when the mode is chosen (amx_bf16_permitted), not by every process.
  if (cpu_has_avx512_bf16()) t->gemm_packed_bf16 = {gemm_bf16_dp2_k256_packed_12x32_avx512bf16, 32, 12};
  if (cpu_has_avx512_bf16() && cpu_has_amx_bf16()) t->gemm_packed_bf16_amx = {gemm_bf16_amx_k256_packed_32x32_amx, 32, 32};
  t->softmax_rows = softmax_rows_avx512;
  t->softmax_exp_rows = softmax_exp_f32_fma_lanes16_avx512;
  t->attention_fused = {attention_f32_fused_softmax_exp_16rows_avx512, 16};
  t->conv_implicit = {conv2d_f32_fma_k256_implicit_12x32_avx512, 32};
}
#endif

#if defined(I2A_HAVE_NEON_KERNELS)
void fill_neon(KernelTable* t) {
  fill_scalar(t);
  t->isa = Isa::kNeon;
  t->gemm_packed = {gemm_f32_fma_k256_packed_6x16_neon, 16, 6};
  t->gemm_packed_narrow = {gemm_f32_fma_k256_packed_12x8_neon, 8, 12};
  t->softmax_rows = softmax_rows_neon;
  t->softmax_exp_rows = softmax_exp_f32_fma_lanes16_neon;
  t->attention_fused = {attention_f32_fused_softmax_exp_4rows_neon, 4};
  t->conv_implicit = {conv2d_f32_fma_k256_implicit_6x16_neon, 16};
}
#endif

bool cpu_supports(Isa isa) {
  switch (isa) {
    case Isa::kScalar: return true;
#if defined(__x86_64__) || defined(__i386__)
    // libgcc's checks include the OS's XSAVE support of the register state.
    case Isa::kAvx2: return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
    case Isa::kAvx512: return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx2") &&
                              __builtin_cpu_supports("fma");
    case Isa::kNeon: return false;
#elif defined(__aarch64__)
    case Isa::kNeon: return true;  // AdvSIMD is mandatory on aarch64
    case Isa::kAvx2:
    case Isa::kAvx512: return false;
#else
    default: return false;
#endif
  }
  return false;
}

std::string built_list() {
  std::string out;
  for (Isa isa : {Isa::kScalar, Isa::kAvx2, Isa::kAvx512, Isa::kNeon})
    if (isa_built(isa)) out += std::string(out.empty() ? "" : ", ") + isa_name(isa);
  return out;
}

}  // namespace

bool cpu_has_avx512_bf16() {
#if defined(I2A_HAVE_X86_KERNELS)
  // CPUID.(EAX=7, ECX=1):EAX bit 5; the zmm state's OS support is part of
  // the avx512f check.
  unsigned eax = 0, ebx = 0, ecx = 0, edx = 0;
  if (!__get_cpuid_count(7, 1, &eax, &ebx, &ecx, &edx)) return false;
  return (eax & (1u << 5)) != 0 && __builtin_cpu_supports("avx512f");
#else
  return false;
#endif
}

bool cpu_has_amx_bf16() {
#if defined(I2A_HAVE_X86_KERNELS)
  // CPUID.(EAX=7, ECX=0):EDX bit 22 AMX-BF16, bit 24 AMX-TILE.
  unsigned eax = 0, ebx = 0, ecx = 0, edx = 0;
  if (!__get_cpuid_count(7, 0, &eax, &ebx, &ecx, &edx)) return false;
  return (edx & (1u << 22)) != 0 && (edx & (1u << 24)) != 0;
#else
  return false;
#endif
}

bool isa_built(Isa isa) {
  switch (isa) {
    case Isa::kScalar: return true;
#if defined(I2A_HAVE_X86_KERNELS)
    case Isa::kAvx2:
    case Isa::kAvx512: return true;
#endif
#if defined(I2A_HAVE_NEON_KERNELS)
    case Isa::kNeon: return true;
#endif
    default: return false;
  }
}

bool isa_supported(Isa isa) { return isa_built(isa) && cpu_supports(isa); }

Isa best_isa() {
  for (Isa isa : {Isa::kAvx512, Isa::kAvx2, Isa::kNeon})
    if (isa_supported(isa)) return isa;
  return Isa::kScalar;
}

const char* isa_name(Isa isa) {
  switch (isa) {
    case Isa::kScalar: return "scalar";
    case Isa::kAvx2: return "avx2";
    case Isa::kAvx512: return "avx512";
    case Isa::kNeon: return "neon";
  }
  return "unknown";
}

Result<Isa> parse_isa(const char* name) {
  for (Isa isa : {Isa::kScalar, Isa::kAvx2, Isa::kAvx512, Isa::kNeon}) {
    if (std::strcmp(name, isa_name(isa)) == 0) return isa;
  }
  return Status::error(std::string("I2A_ISA: unknown instruction set '") + name +
                       "', expected scalar, avx2, avx512 or neon");
}

Status init_kernels_for(Isa isa) {
  if (!isa_built(isa)) {
    return Status::error(std::string("instruction set '") + isa_name(isa) +
                         "' has no kernels in this build (built: " + built_list() + ")");
  }
  if (!cpu_supports(isa)) {
    return Status::error(std::string("instruction set '") + isa_name(isa) +
                         "' is not supported by this CPU (best supported: " + isa_name(best_isa()) + ")");
  }
  KernelTable t;
  switch (isa) {
#if defined(I2A_HAVE_X86_KERNELS)
    case Isa::kAvx2: fill_avx2(&t); break;
    case Isa::kAvx512: fill_avx512(&t); break;
#endif
#if defined(I2A_HAVE_NEON_KERNELS)
    case Isa::kNeon: fill_neon(&t); break;
#endif
    default: fill_scalar(&t); break;
  }
  g_table = t;
  g_initialised = true;
  return Status::ok();
}

Status init_kernels() {
  const char* forced = std::getenv("I2A_ISA");
  if (forced != nullptr && forced[0] != '\0') {
    Result<Isa> isa = parse_isa(forced);
    if (!isa.is_ok()) return isa.status();
    return init_kernels_for(isa.value());
  }
  if (g_initialised) return Status::ok();
  return init_kernels_for(best_isa());
}

const KernelTable& kernel_table() { return g_table; }

}  // namespace i2a::kernels
