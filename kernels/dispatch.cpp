// Fills the kernel table once. Adding an ISA: write kernels/<family>/*_<isa>.cpp
// with per-file flags (CMakeLists.txt), a fill_<isa>() here, a CPU feature
// check in isa_supported(), and its entry in kernel_list.h.
#include "kernels/dispatch.h"

#include <cstdlib>
#include <cstring>
#include <string>

namespace i2a::kernels {
namespace {

KernelTable g_table;
bool g_initialised = false;

bool cpu_has_fma() {
#if defined(__x86_64__) || defined(__i386__)
  return __builtin_cpu_supports("fma");
#else
  return false;
#endif
}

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
  t->rotary_apply = rotary_apply_scalar;
  t->bilinear_resize = bilinear_resize_scalar;
}

bool isa_built(Isa isa) { return isa == Isa::kScalar; }

}  // namespace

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
                         "' has no kernels in this build (available: scalar)");
  }
  KernelTable t;
  fill_scalar(&t);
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
  return init_kernels_for(Isa::kScalar);  // the best built ISA
}

const KernelTable& kernel_table() { return g_table; }

}  // namespace i2a::kernels
