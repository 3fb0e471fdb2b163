// Seeded, counter-based normal draws: Philox4x32-10 (Random123) + Box-Muller.
//
// Stream layout (docs/runtime.md §Randomness), so that a seed names a result:
//   key     = (seed & 0xffffffff, seed >> 32)
//   counter = (e / 4, draw, b, 0) for element e of batch item b in draw d;
//   draw 0 is the initial trajectory x_T (L x 9 per item), draw 2k+1 the
//   position noise (L x 3) and draw 2k+2 the rotation noise (L x 6) of the
//   k-th denoising step (timestep T-1-k); e is the row-major index inside the
//   item's (L, D) block.
// The four 32-bit words w0..w3 of one Philox block give four normals through
// Box-Muller in double: u = (w + 0.5) * 2^-32 in (0, 1);
//   z(2p) = sqrt(-2 ln u(2p)) cos(2 pi u(2p+1)), z(2p+1) = ... sin(...),
// rounded to float32; element e takes z(e % 4).
#pragma once

#include <array>
#include <cstdint>

namespace i2a::runtime {

// Raw Philox4x32-10 block (Random123's philox4x32).
std::array<uint32_t, 4> philox4x32_10(const std::array<uint32_t, 4>& counter,
                                      const std::array<uint32_t, 2>& key);

// Four standard normals from one block.
std::array<float, 4> box_muller4(const std::array<uint32_t, 4>& words);

// Fills out[0..count) with the normals of (seed, draw, b) for elements 0..count-1.
void fill_normals(uint64_t seed, uint32_t draw, uint32_t batch_item, float* out, int64_t count);

}  // namespace i2a::runtime
