// Portable FMA-chain GEMM (contract in gemm.h); std::fma may be a libm call
// here, so dispatch prefers gemm_fma_k256_fma3.cpp on CPUs with FMA.
#include "kernels/gemm/gemm.h"
#include "kernels/gemm/gemm_fma_k256.inc"

namespace i2a::kernels {

void gemm_f32_fma_k256_scalar(const GemmArgs& args, const GemmRange& range) {
  gemm_fma_k256_impl<4, 8>(args, range);
}

}  // namespace i2a::kernels
