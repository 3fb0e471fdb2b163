// Useful floating-point operations of one inference, by stage, counted once
// from the policy's shapes (2 per multiply-add of every GEMM, attention
// product and convolution the engine must do; elementwise work, LayerNorm,
// softmax and farthest point sampling are not counted). Work the engine
// skips as dead (the FPN levels nobody reads, the rows of the last branch
// layers nobody reads) is not counted either; hoisted work (context K/V,
// the time-embedding MLP) is counted where it is done, once.
// Used by `i2a bench` for GFLOP/s and the share of the measured peak.
#pragma once

#include <cstdint>

#include "model_format/policy_config.h"

namespace i2a::runtime {

struct StageFlops {
  double backbone_fpn = 0;    // one camera image: ResNet + FPN level res3
  double encoder_rest = 0;    // everything of the encoder after the images, incl. per-inference hoisting
  double denoising_step = 0;  // one head call
  double full_inference = 0;  // all images + encoder_rest + steps x denoising_step
};

StageFlops count_flops(const model_format::PolicyConfig& config, int64_t B, int64_t L);

}  // namespace i2a::runtime
