#include "runtime/bf16_weights.h"

#include <algorithm>
#include <string>

#include "kernels/gemm/packed_gemm_bf16.h"

namespace i2a::runtime {
namespace {

struct Converter {
  const float* packed;
  int64_t nr;
  uint16_t* bf16;

  void operator()(const LinearW& w) const {
    if (w.packed == nullptr) return;
    const int64_t K = w.in, kp = (K + 1) / 2 * 2;
    uint16_t* dst = bf16 + 2 * (w.packed - packed);
    for (int64_t n0 = 0; n0 < w.out; n0 += nr) {
      // One float32 panel is a K x nr row-major matrix (zero-padded columns).
      kernels::pack_b_bf16_from_cols(w.packed + n0 * K, nr, K, nr, nr, dst + n0 * kp);
    }
  }
  void operator()(const MhaW& m) const {
    (*this)(m.q);
    (*this)(m.kv);
    (*this)(m.out);
  }
  void operator()(const AttnModuleW& m) const {
    for (const AttnLayerW& l : m.attn) {
      (*this)(l.mha);
      if (l.adaln) (*this)(l.modulation);
    }
    for (const FfwLayerW& l : m.ffw) {
      (*this)(l.linear1);
      (*this)(l.linear2);
      if (l.adaln) (*this)(l.modulation);
    }
  }
};

}  // namespace

Result<kernels::PackedGemmBf16> select_bf16_kernel(const kernels::KernelTable& k, HeadPrecision precision) {
  if (k.gemm_packed_bf16.fn == nullptr) {
    return Status::error(std::string("precision bf16: needs AVX512-BF16 (vdpbf16ps) with the avx512 kernels; ") +
                         (kernels::cpu_has_avx512_bf16()
                              ? std::string("the kernel table's instruction set is ") + kernels::isa_name(k.isa) +
                                    " (I2A_ISA?)"
                              : std::string("this CPU has no avx512_bf16")) +
                         " (use the default fp32 precision)");
  }
  if (k.gemm_packed_bf16.nr != k.gemm_packed.nr) {
    return Status::error("precision bf16: the bf16 kernel's panel width " + std::to_string(k.gemm_packed_bf16.nr) +
                         " differs from the float32 kernel's " + std::to_string(k.gemm_packed.nr));
  }
#if defined(__x86_64__)
  if (precision == HeadPrecision::kBf16 && k.gemm_packed_bf16_amx.fn != nullptr &&
      k.gemm_packed_bf16_amx.nr == k.gemm_packed.nr && kernels::amx_bf16_permitted())
    return k.gemm_packed_bf16_amx;
#else
  (void)precision;
#endif
  return k.gemm_packed_bf16;
}

void pack_head_weights_bf16(const ModelWeights& w, const float* packed, int64_t packed_floats, int64_t nr,
                            uint16_t* bf16) {
  std::fill(bf16, bf16 + 2 * packed_floats, uint16_t{0x7fc0});  // bf16 quiet NaN
  const Converter convert{packed, nr, bf16};
  convert(w.traj_encoder);
  for (const ParallelLayerW& l : w.traj_lang) {
    convert(l.mha);
    if (l.ffn) {
      convert(l.ffn0);
      convert(l.ffn3);
    }
  }
  convert(w.cross_attn);
  convert(w.self_attn);
  convert(w.rotation_attn);
  convert(w.position_attn);
  for (const LinearW* l : {&w.rotation_proj, &w.rotation_pred0, &w.rotation_pred2, &w.position_proj,
                           &w.position_pred0, &w.position_pred2, &w.openess_pred0, &w.openess_pred2})
    convert(*l);
}

}  // namespace i2a::runtime
