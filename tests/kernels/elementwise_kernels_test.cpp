// LayerNorm, softmax, rotary application and bilinear resizing against
// their definitions (double references), and PyTorch's exact bilinear
// arithmetic on the policy's 256 -> 32 resize.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>

#include "kernels/attention/exp_nonpositive.h"
#include "kernels/attention/rotary.h"
#include "kernels/attention/softmax.h"
#include "kernels/norm/layernorm.h"
#include "kernels/resize/bilinear.h"
#include "tests/kernels/kernel_test_util.h"

namespace i2a::kernels {
namespace {

using testing::random_vector;

double D(float v) { return static_cast<double>(v); }
double D(int64_t v) { return static_cast<double>(v); }

TEST(LayerNorm, MatchesDoubleDefinition) {
  const int64_t rows = 7, n = 120;
  auto x = random_vector(static_cast<size_t>(rows * n), 1, 3.0f);
  for (size_t i = 0; i < x.size(); ++i) x[i] += 5.0f;  // a large mean
  const auto gamma = random_vector(static_cast<size_t>(n), 2);
  const auto beta = random_vector(static_cast<size_t>(n), 3);
  std::vector<float> y(x.size());
  layernorm_scalar(x.data(), n, gamma.data(), beta.data(), 1e-5f, y.data(), 0, 3);
  layernorm_scalar(x.data(), n, gamma.data(), beta.data(), 1e-5f, y.data(), 3, rows);
  for (int64_t r = 0; r < rows; ++r) {
    double mean = 0, var = 0;
    for (int64_t i = 0; i < n; ++i) mean += D(x[static_cast<size_t>(r * n + i)]);
    mean /= D(n);
    for (int64_t i = 0; i < n; ++i) var += std::pow(D(x[static_cast<size_t>(r * n + i)]) - mean, 2);
    var /= D(n);
    for (int64_t i = 0; i < n; ++i) {
      const double want = (D(x[static_cast<size_t>(r * n + i)]) - mean) / std::sqrt(var + 1e-5) * D(gamma[static_cast<size_t>(i)]) +
                          D(beta[static_cast<size_t>(i)]);
      ASSERT_NEAR(D(y[static_cast<size_t>(r * n + i)]), want, 1e-6 * (1 + std::abs(want)));
    }
  }
  // In place gives the same bits.
  std::vector<float> z = x;
  layernorm_scalar(z.data(), n, gamma.data(), beta.data(), 1e-5f, z.data(), 0, rows);
  EXPECT_TRUE(testing::bit_equal(y, z));
}

TEST(ExpNonpositive, WithinTwoUlpOverTheWholeRange) {
  double worst_ulp = 0;
  for (float x = 0.0f; x > -87.0f; x = std::nextafter(x, -100.0f) - 1e-4f * std::abs(x) - 1e-30f) {
    const double want = std::exp(D(x));
    const float got = exp_nonpositive(x);
    const double ulp = D(std::nextafter(static_cast<float>(want), 1e30f) - static_cast<float>(want));
    worst_ulp = std::max(worst_ulp, std::abs(D(got) - want) / ulp);
  }
  std::printf("exp_nonpositive: worst error %.3f ulp\n", worst_ulp);
  EXPECT_LE(worst_ulp, 2.0);
  // The 4-lane version gives the same bits.
  for (float x0 = 0.0f; x0 > -90.0f; x0 -= 0.37f) {
    const v4f_exp v = {x0, x0 * 0.5f, x0 - 0.001f, x0 * 0.9f};
    const v4f_exp y = exp_nonpositive4(v);
    for (int l = 0; l < 4; ++l) ASSERT_EQ(y[l], exp_nonpositive(v[l])) << v[l];
  }
  EXPECT_EQ(exp_nonpositive(0.0f), 1.0f);
  EXPECT_EQ(exp_nonpositive(-100.0f), 0.0f);
  EXPECT_EQ(exp_nonpositive(-std::numeric_limits<float>::infinity()), 0.0f);
}

TEST(Softmax, RowsSumToOneAndMatchDefinition) {
  for (int64_t n : {1, 3, 4, 53, 411, 2048}) {
    SCOPED_TRACE(n);
    auto x = random_vector(static_cast<size_t>(2 * n), static_cast<uint32_t>(n), 4.0f);
    const auto orig = x;
    softmax_rows_scalar(x.data(), n, n, 0, 2);
    for (int64_t r = 0; r < 2; ++r) {
      double mx = -1e30, sum = 0, total = 0;
      for (int64_t j = 0; j < n; ++j) mx = std::max(mx, static_cast<double>(orig[static_cast<size_t>(r * n + j)]));
      for (int64_t j = 0; j < n; ++j) sum += std::exp(D(orig[static_cast<size_t>(r * n + j)]) - mx);
      for (int64_t j = 0; j < n; ++j) {
        const double want = std::exp(D(orig[static_cast<size_t>(r * n + j)]) - mx) / sum;
        ASSERT_NEAR(D(x[static_cast<size_t>(r * n + j)]), want, 2e-7 * (1 + want) + 1e-9);
        total += D(x[static_cast<size_t>(r * n + j)]);
      }
      EXPECT_NEAR(total, 1.0, 1e-5);
    }
  }
}

TEST(Rotary, RotatesEachPairByItsCode) {
  const int64_t rows = 3, n = 12, ld = 20;
  auto x = random_vector(static_cast<size_t>(rows * ld), 4);
  const auto angles = random_vector(static_cast<size_t>(rows * n), 5);
  std::vector<float> cs(angles.size()), sn(angles.size());
  for (size_t i = 0; i < angles.size(); ++i) {
    // Codes come in equal pairs, as the policy's rotary code.
    const float a = angles[i & ~size_t{1}];
    cs[i] = std::cos(a);
    sn[i] = std::sin(a);
  }
  const auto orig = x;
  rotary_apply_scalar(x.data(), n, ld, cs.data(), sn.data(), 0, rows);
  for (int64_t r = 0; r < rows; ++r) {
    for (int64_t i = 0; i < n; i += 2) {
      const size_t o = static_cast<size_t>(r * ld + i), c = static_cast<size_t>(r * n + i);
      const float x0 = orig[o], x1 = orig[o + 1];
      EXPECT_EQ(x[o], x0 * cs[c] + (-x1) * sn[c]);
      EXPECT_EQ(x[o + 1], x1 * cs[c + 1] + x0 * sn[c + 1]);
      // A rotation keeps the pair's length.
      EXPECT_NEAR(D(std::hypot(x[o], x[o + 1])), D(std::hypot(x0, x1)), 1e-5);
    }
    for (int64_t i = n; i < ld; ++i) EXPECT_EQ(x[static_cast<size_t>(r * ld + i)], orig[static_cast<size_t>(r * ld + i)]);
  }
}

TEST(Bilinear, PolicyResizeAveragesTheFourCentrePixels) {
  // 256 -> 32: source coordinate 8 d + 3.5, weights exactly 1/2.
  const int64_t h = 256, w = 256, oh = 32, ow = 32;
  const auto x = random_vector(static_cast<size_t>(2 * h * w), 6);
  std::vector<float> y(static_cast<size_t>(2 * oh * ow));
  bilinear_resize_scalar(x.data(), h, w, y.data(), oh, ow, 0, 2);
  for (int64_t c = 0; c < 2; ++c)
    for (int64_t oy = 0; oy < oh; ++oy)
      for (int64_t ox = 0; ox < ow; ++ox) {
        const auto at = [&](int64_t yy, int64_t xx) { return x[static_cast<size_t>((c * h + yy) * w + xx)]; };
        const int64_t y0 = 8 * oy + 3, x0 = 8 * ox + 3;
        const float top = 0.5f * at(y0, x0) + 0.5f * at(y0, x0 + 1);
        const float bottom = 0.5f * at(y0 + 1, x0) + 0.5f * at(y0 + 1, x0 + 1);
        ASSERT_EQ(y[static_cast<size_t>((c * oh + oy) * ow + ox)], 0.5f * top + 0.5f * bottom);
      }
}

TEST(Bilinear, GeneralScalesMatchTheAlignCornersFalseFormula) {
  const int64_t h = 7, w = 5, oh = 10, ow = 3;
  const auto x = random_vector(static_cast<size_t>(h * w), 7);
  std::vector<float> y(static_cast<size_t>(oh * ow));
  bilinear_resize_scalar(x.data(), h, w, y.data(), oh, ow, 0, 1);
  for (int64_t oy = 0; oy < oh; ++oy)
    for (int64_t ox = 0; ox < ow; ++ox) {
      const double sy = std::max(0.0, (D(oy) + 0.5) * D(h) / D(oh) - 0.5), sx = std::max(0.0, (D(ox) + 0.5) * D(w) / D(ow) - 0.5);
      const int64_t y0 = static_cast<int64_t>(sy), x0 = static_cast<int64_t>(sx);
      const int64_t y1 = std::min(y0 + 1, h - 1), x1 = std::min(x0 + 1, w - 1);
      const double ly = sy - D(y0), lx = sx - D(x0);
      const auto at = [&](int64_t yy, int64_t xx) { return static_cast<double>(x[static_cast<size_t>(yy * w + xx)]); };
      const double want = (1 - ly) * ((1 - lx) * at(y0, x0) + lx * at(y0, x1)) + ly * ((1 - lx) * at(y1, x0) + lx * at(y1, x1));
      ASSERT_NEAR(D(y[static_cast<size_t>(oy * ow + ox)]), want, 1e-5);
    }
}

}  // namespace
}  // namespace i2a::kernels
