// Position codes: the rotary codes of the golden context points agree with
// the reference's fps_pos to float32 rounding; sinusoidal embedding shape.
#include <gtest/gtest.h>

#include <cmath>

#include "runtime/position_code.h"
#include "tests/runtime/runtime_test_support.h"

namespace i2a::runtime {
namespace {

using testing::golden_dir;
using testing::load_golden;

TEST(PositionCode, RotaryCodesOfTheGoldenContext) {
  if (golden_dir().empty()) GTEST_SKIP() << "shared golden data is absent";
  const NpyArray context = load_golden("context");    // (1, 2048, 3)
  const NpyArray idx = load_golden("fps_indices");    // (1, 409)
  const NpyArray want = load_golden("fps_pos");       // (1, 409, 120, 2)
  std::vector<float> cs(120), sn(120);
  double max_err = 0;
  int64_t exact = 0;
  for (int i = 0; i < 409; ++i) {
    rotary3d(context.f32() + idx.i64()[i] * 3, 3, 1, 120, cs.data(), sn.data());
    for (int f = 0; f < 120; ++f) {
      const float wc = want.f32()[(i * 120 + f) * 2], ws = want.f32()[(i * 120 + f) * 2 + 1];
      max_err = std::max({max_err, std::abs(static_cast<double>(cs[static_cast<size_t>(f)] - wc)),
                          std::abs(static_cast<double>(sn[static_cast<size_t>(f)] - ws))});
      exact += (cs[static_cast<size_t>(f)] == wc) + (sn[static_cast<size_t>(f)] == ws);
    }
  }
  std::printf("rotary codes: max abs error %.3g, %lld of %d values bit-exact\n", max_err,
              static_cast<long long>(exact), 409 * 240);
  EXPECT_LE(max_err, 1.2e-7);  // 1 ulp of values in [-1, 1]
}

TEST(PositionCode, SinusoidalEmbeddingOfZeroAndOne) {
  std::vector<float> e(120);
  sinusoidal_embedding(0.0f, 120, e.data());
  for (int i = 0; i < 60; ++i) {
    EXPECT_EQ(e[static_cast<size_t>(i)], 0.0f);
    EXPECT_EQ(e[static_cast<size_t>(60 + i)], 1.0f);
  }
  sinusoidal_embedding(1.0f, 120, e.data());
  EXPECT_NEAR(static_cast<double>(e[0]), std::sin(1.0), 1e-7);  // frequency 1 first
  EXPECT_NEAR(static_cast<double>(e[59]), std::sin(1e-4), 1e-9);  // 10000^-1 last
}

}  // namespace
}  // namespace i2a::runtime
