#include "runtime/philox_normal.h"

#include <Random123/philox.h>

#include <cmath>

namespace i2a::runtime {

std::array<uint32_t, 4> philox4x32_10(const std::array<uint32_t, 4>& counter,
                                      const std::array<uint32_t, 2>& key) {
  r123::Philox4x32_R<10> rng;
  r123::Philox4x32_R<10>::ctr_type c = {{counter[0], counter[1], counter[2], counter[3]}};
  r123::Philox4x32_R<10>::key_type k = {{key[0], key[1]}};
  const auto r = rng(c, k);
  return {r[0], r[1], r[2], r[3]};
}

std::array<float, 4> box_muller4(const std::array<uint32_t, 4>& w) {
  constexpr double kTwoPow32Inv = 1.0 / 4294967296.0;
  constexpr double kTwoPi = 6.283185307179586476925286766559;
  std::array<float, 4> z{};
  for (int p = 0; p < 2; ++p) {
    const double u1 = (static_cast<double>(w[2 * p]) + 0.5) * kTwoPow32Inv;
    const double u2 = (static_cast<double>(w[2 * p + 1]) + 0.5) * kTwoPow32Inv;
    const double r = std::sqrt(-2.0 * std::log(u1));
    z[2 * p] = static_cast<float>(r * std::cos(kTwoPi * u2));
    z[2 * p + 1] = static_cast<float>(r * std::sin(kTwoPi * u2));
  }
  return z;
}

void fill_normals(uint64_t seed, uint32_t draw, uint32_t batch_item, float* out, int64_t count) {
  const std::array<uint32_t, 2> key = {static_cast<uint32_t>(seed & 0xffffffffu),
                                       static_cast<uint32_t>(seed >> 32)};
  for (int64_t e = 0; e < count; e += 4) {
    const auto words = philox4x32_10({static_cast<uint32_t>(e / 4), draw, batch_item, 0}, key);
    const auto z = box_muller4(words);
    for (int64_t i = 0; i < 4 && e + i < count; ++i) out[e + i] = z[static_cast<size_t>(i)];
  }
}

}  // namespace i2a::runtime
