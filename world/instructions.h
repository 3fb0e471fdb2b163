// Instruction features. No CLIP text encoder (and no CLIP weights) exist in
// this project, so each of the kInstructionCount task instructions
// (scene.h: on_top, inside, beside left/right/front/back) gets a fixed
// stand-in for CLIP's text features: a (53, 512) float32 matrix, the shape
// the official code feeds (53 tokens of CLIP ViT-B/32's last hidden state),
// drawn from SplitMix64 seeded by the instruction id. Tokens past a
// sentence length of 8 + id are zero, as padded CLIP features would be.
// These are per-task identifiers, not language: a policy trained on them
// cannot generalise to new wording. Documented in docs/world.md.
#pragma once

#include <vector>

namespace i2a::world {

inline constexpr int kInstructionTokens = 53;
inline constexpr int kInstructionWidth = 512;

// Row-major (53, 512); empty for an id outside [0, kInstructionCount).
std::vector<float> instruction_embedding(int instruction_id);

}  // namespace i2a::world
