// Philox4x32-10 against Random123's published known-answer vectors
// (kat_vectors: philox4x32 10 rounds), and the documented normal stream.
#include <gtest/gtest.h>

#include <cmath>

#include "runtime/philox_normal.h"

namespace i2a::runtime {
namespace {

TEST(Philox, KnownAnswerVectors) {
  struct Kat {
    std::array<uint32_t, 4> ctr;
    std::array<uint32_t, 2> key;
    std::array<uint32_t, 4> out;
  };
  const Kat kats[] = {
      {{0, 0, 0, 0}, {0, 0}, {0x6627e8d5, 0xe169c58d, 0xbc57ac4c, 0x9b00dbd8}},
      {{0xffffffff, 0xffffffff, 0xffffffff, 0xffffffff}, {0xffffffff, 0xffffffff},
       {0x408f276d, 0x41c83b0e, 0xa20bc7c6, 0x6d5451fd}},
      {{0x243f6a88, 0x85a308d3, 0x13198a2e, 0x03707344}, {0xa4093822, 0x299f31d0},
       {0xd16cfe09, 0x94fdcceb, 0x5001e420, 0x24126ea1}},
  };
  for (const Kat& k : kats) EXPECT_EQ(philox4x32_10(k.ctr, k.key), k.out);
}

TEST(Philox, StreamLayoutIsPrefixStableAndDrawSeparated) {
  // Element e of (seed, draw, item) does not depend on how many are drawn.
  std::vector<float> a(37), b(5);
  fill_normals(42, 3, 1, a.data(), 37);
  fill_normals(42, 3, 1, b.data(), 5);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(a[static_cast<size_t>(i)], b[static_cast<size_t>(i)]);
  // The documented counter of element 6: block 1, lane 2.
  const auto z = box_muller4(philox4x32_10({1, 3, 1, 0}, {42, 0}));
  EXPECT_EQ(a[6], z[2]);
  // Different draw, item or seed: different numbers.
  std::vector<float> c(37), d(37), e(37);
  fill_normals(42, 4, 1, c.data(), 37);
  fill_normals(42, 3, 2, d.data(), 37);
  fill_normals(43, 3, 1, e.data(), 37);
  EXPECT_NE(a, c);
  EXPECT_NE(a, d);
  EXPECT_NE(a, e);
  // 64-bit seeds use both key words.
  std::vector<float> f(8), g(8);
  fill_normals(1ull << 32, 0, 0, f.data(), 8);
  fill_normals(0, 0, 0, g.data(), 8);
  EXPECT_NE(f, g);
}

TEST(Philox, NormalsHaveUnitMoments) {
  const int64_t n = 200000;
  std::vector<float> v(static_cast<size_t>(n));
  fill_normals(7, 0, 0, v.data(), n);
  double mean = 0, var = 0, m4 = 0;
  for (float x : v) mean += static_cast<double>(x);
  mean /= static_cast<double>(n);
  for (float x : v) {
    const double d = static_cast<double>(x) - mean;
    var += d * d;
    m4 += d * d * d * d;
  }
  var /= static_cast<double>(n);
  m4 /= static_cast<double>(n);
  EXPECT_NEAR(mean, 0.0, 0.01);
  EXPECT_NEAR(var, 1.0, 0.01);
  EXPECT_NEAR(m4 / (var * var), 3.0, 0.05);  // kurtosis of a normal
  for (float x : v) ASSERT_TRUE(std::isfinite(x));
}

}  // namespace
}  // namespace i2a::runtime
