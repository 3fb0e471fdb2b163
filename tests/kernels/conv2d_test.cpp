// im2col + GEMM convolution against a naive direct convolution, and average
// pooling against its definition, including range splits (threads).
#include <gtest/gtest.h>

#include <string>

#include "kernels/conv2d/conv2d.h"
#include "kernels/gemm/gemm.h"
#include "tests/kernels/kernel_test_util.h"

namespace i2a::kernels {
namespace {

using testing::random_vector;

std::vector<double> naive_conv(const std::vector<float>& x, const std::vector<float>& w, const std::vector<float>& b,
                               const ConvGeometry& g, int64_t cout) {
  const int64_t ho = g.out_height(), wo = g.out_width();
  std::vector<double> y(static_cast<size_t>(cout * ho * wo));
  for (int64_t co = 0; co < cout; ++co)
    for (int64_t oy = 0; oy < ho; ++oy)
      for (int64_t ox = 0; ox < wo; ++ox) {
        double acc = static_cast<double>(b[static_cast<size_t>(co)]);
        for (int64_t ci = 0; ci < g.channels; ++ci)
          for (int64_t dy = 0; dy < g.kernel; ++dy)
            for (int64_t dx = 0; dx < g.kernel; ++dx) {
              const int64_t iy = oy * g.stride - g.pad + dy, ix = ox * g.stride - g.pad + dx;
              if (iy < 0 || iy >= g.height || ix < 0 || ix >= g.width) continue;
              acc += static_cast<double>(x[static_cast<size_t>((ci * g.height + iy) * g.width + ix)]) *
                     static_cast<double>(w[static_cast<size_t>(((co * g.channels + ci) * g.kernel + dy) * g.kernel + dx)]);
            }
        y[static_cast<size_t>((co * ho + oy) * wo + ox)] = acc;
      }
  return y;
}

TEST(Conv2d, Im2colGemmMatchesDirectConvolution) {
  struct Case {
    int64_t cin, h, w, k, stride, pad, cout;
  };
  const Case cases[] = {{3, 17, 16, 3, 2, 1, 5}, {4, 9, 9, 3, 1, 1, 8}, {6, 8, 8, 1, 1, 0, 7}, {2, 5, 7, 3, 1, 0, 3}};
  uint32_t seed = 10;
  for (const Case& c : cases) {
    SCOPED_TRACE("cin=" + std::to_string(c.cin) + " h=" + std::to_string(c.h) + " k=" + std::to_string(c.k) +
                 " stride=" + std::to_string(c.stride) + " seed=" + std::to_string(seed));
    ConvGeometry g{c.cin, c.h, c.w, c.k, c.stride, c.pad};
    const auto x = random_vector(static_cast<size_t>(c.cin * c.h * c.w), seed++);
    const auto w = random_vector(static_cast<size_t>(c.cout * c.cin * c.k * c.k), seed++);
    const auto b = random_vector(static_cast<size_t>(c.cout), seed++);
    const int64_t rows = c.cin * c.k * c.k, p = g.out_height() * g.out_width();
    std::vector<float> cols(static_cast<size_t>(rows * p), 99.0f);
    im2col_scalar(x.data(), g, cols.data(), 0, rows / 2);
    im2col_scalar(x.data(), g, cols.data(), rows / 2, rows);
    std::vector<float> y(static_cast<size_t>(c.cout * p));
    GemmArgs a;
    a.M = c.cout;
    a.N = p;
    a.K = rows;
    a.a = w.data();
    a.lda = rows;
    a.b = cols.data();
    a.ldb = p;
    a.c = y.data();
    a.ldc = p;
    a.bias_m = b.data();
    gemm_f32_acc64_scalar(a, {0, a.M, 0, a.N});
    const auto want = naive_conv(x, w, b, g, c.cout);
    for (size_t i = 0; i < y.size(); ++i) ASSERT_NEAR(static_cast<double>(y[i]), want[i], 1e-6 * (1.0 + std::abs(want[i]))) << i;
  }
}

TEST(Conv2d, AvgPoolIsTheMeanOfEachWindow) {
  const int64_t c = 5, h = 8, w = 12, s = 2;
  const auto x = random_vector(static_cast<size_t>(c * h * w), 3);
  std::vector<float> y(static_cast<size_t>(c * (h / s) * (w / s)));
  avgpool_scalar(x.data(), c, h, w, s, y.data(), 0, 2);
  avgpool_scalar(x.data(), c, h, w, s, y.data(), 2, c);
  for (int64_t ch = 0; ch < c; ++ch)
    for (int64_t oy = 0; oy < h / s; ++oy)
      for (int64_t ox = 0; ox < w / s; ++ox) {
        float sum = 0.0f;
        for (int64_t dy = 0; dy < s; ++dy)
          for (int64_t dx = 0; dx < s; ++dx) sum += x[static_cast<size_t>((ch * h + oy * s + dy) * w + ox * s + dx)];
        ASSERT_EQ(y[static_cast<size_t>((ch * (h / s) + oy) * (w / s) + ox)], sum / 4.0f);
      }
}

}  // namespace
}  // namespace i2a::kernels
