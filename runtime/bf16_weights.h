// The opt-in bf16 mode's weights (EngineOptions::head_precision = kBf16):
// at prepare, every Linear weight of the denoising head is converted from
// its float32 panels (packed_gemm.h) into bf16 panels of the same width
// (packed_gemm_bf16.h), at twice its float offset in a region as large in
// bytes as the float32 packed weights (Bf16Weights::of). The region is
// first filled with bf16 NaN, so a Linear that were missed would turn the
// head's output into NaN instead of silently reading another layer.
#pragma once

#include <cstdint>

#include "common/status.h"
#include "kernels/dispatch.h"
#include "runtime/model_weights.h"
#include "runtime/nn_ops.h"
#include "runtime/policy_engine.h"

namespace i2a::runtime {

// The bf16 kernel for the mode: AMX where the table has it and the OS
// grants the tile state (kBf16 only), else AVX512-BF16; an error naming the
// mode, the ISA and what is missing where there is none.
Result<kernels::PackedGemmBf16> select_bf16_kernel(const kernels::KernelTable& k, HeadPrecision precision);

// Converts the head's Linear weights; bf16 has 2 x packed_floats elements.
void pack_head_weights_bf16(const ModelWeights& w, const float* packed, int64_t packed_floats, int64_t nr,
                            uint16_t* bf16);

}  // namespace i2a::runtime
