// SplitMix64: the small seeded generator for everything that is not the
// policy's own noise (that is Philox, runtime/philox_noise.h): synthetic
// weights, fuzz mutations, RANSAC and test data. Portable by construction
// (no std:: distributions, whose output differs between standard
// libraries), so a seed reproduces the same draws everywhere.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <numbers>

namespace i2a {

struct SplitMix64 {
  uint64_t state;
  explicit SplitMix64(uint64_t seed) : state(seed) {}
  uint64_t next() {
    uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  // Uniform in [0, n) (n > 0), via the high bits (bias < 2^-32 for n < 2^32).
  size_t below(size_t n) { return n == 0 ? 0 : static_cast<size_t>((next() >> 32) * static_cast<uint64_t>(n) >> 32); }
  // Uniform in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  // Standard normal (Box-Muller; one value per call, the other discarded).
  double normal() {
    double u1 = uniform();
    while (u1 <= 0.0) u1 = uniform();
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
  }
};

}  // namespace i2a
