// Implicit-GEMM convolutions (I2A_CONV_GEMM_KERNELS) against im2col_scalar
// followed by the fma_k256 contract with a per-row bias, element by element
// and bit for bit: 1x1 / 3x3 / 7x7, stride 1 and 2, padding, K below / above
// the 256 block, output rows and pixels below / at / above the tiles, ReLU,
// guard cells after the output, splits over pixels (panel-aligned) and rows.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>

#include "kernels/conv2d/conv_gemm.h"
#include "kernels/dispatch.h"
#include "kernels/kernel_list.h"
#include "tests/kernels/kernel_test_util.h"

namespace i2a::kernels {
namespace {

using testing::random_vector;

struct ConvVariant {
  const char* name;
  ConvGemmFn fn;
  Isa isa;
  int64_t mr, nr;
};

const ConvVariant kConv[] = {
#define I2A_ENTRY(family, fn, isa, mr, nr) {#fn, fn, isa, mr, nr},
    I2A_CONV_GEMM_KERNELS(I2A_ENTRY)
#undef I2A_ENTRY
};

struct Geometry {
  int64_t cin, h, w, k, stride, pad, cout;
};

constexpr float kGuard = 3.5f;

void check(const ConvVariant& v, const Geometry& s, bool bias, bool relu, uint32_t seed, bool split) {
  ConvGemmArgs g;
  g.geo = ConvGeometry{s.cin, s.h, s.w, s.k, s.stride, s.pad};
  g.cout = s.cout;
  const int64_t K = s.cin * s.k * s.k;
  const int64_t P = g.geo.out_height() * g.geo.out_width();
  SCOPED_TRACE(std::string(v.name) + " cin=" + std::to_string(s.cin) + " " + std::to_string(s.h) + "x" +
               std::to_string(s.w) + " k=" + std::to_string(s.k) + " s=" + std::to_string(s.stride) + " pad=" +
               std::to_string(s.pad) + " cout=" + std::to_string(s.cout) + " bias=" + std::to_string(bias) +
               " relu=" + std::to_string(relu) + " seed=" + std::to_string(seed));
  const std::vector<float> x = random_vector(static_cast<size_t>(s.cin * s.h * s.w), seed);
  const std::vector<float> w = random_vector(static_cast<size_t>(s.cout * K), seed + 1);
  const std::vector<float> b = random_vector(static_cast<size_t>(s.cout), seed + 2);
  std::vector<float> y(static_cast<size_t>(s.cout * P + 17), kGuard);
  std::vector<float> panel(static_cast<size_t>(conv_panel_floats(v.nr)));
  g.w = w.data();
  g.bias = bias ? b.data() : nullptr;
  g.x = x.data();
  g.y = y.data();
  g.relu = relu;
  if (split) {
    const int64_t pm = (P / v.nr / 2) * v.nr, mm = s.cout / 2;
    v.fn(g, {0, mm, 0, pm}, panel.data());
    v.fn(g, {mm, s.cout, 0, pm}, panel.data());
    v.fn(g, {0, s.cout, pm, P}, panel.data());
  } else {
    v.fn(g, {0, s.cout, 0, P}, panel.data());
  }
  std::vector<float> cols(static_cast<size_t>(K * P));
  im2col_scalar(x.data(), g.geo, cols.data(), 0, K);
  for (int64_t m = 0; m < s.cout; ++m)
    for (int64_t p = 0; p < P; ++p) {
      float c = bias ? b[static_cast<size_t>(m)] : 0.0f;
      for (int64_t k0 = 0; k0 < K; k0 += 256) {
        float acc = 0.0f;
        for (int64_t k = k0; k < std::min<int64_t>(K, k0 + 256); ++k)
          acc = std::fma(w[static_cast<size_t>(m * K + k)], cols[static_cast<size_t>(k * P + p)], acc);
        c = c + acc;
      }
      const float want = (relu && c < 0.0f) ? 0.0f : c;
      const float got = y[static_cast<size_t>(m * P + p)];
      ASSERT_EQ(std::memcmp(&want, &got, 4), 0) << "output (" << m << ", " << p << "): " << got << " vs " << want;
    }
  for (size_t i = static_cast<size_t>(s.cout * P); i < y.size(); ++i) ASSERT_EQ(y[i], kGuard) << "guard " << i;
}

TEST(ConvGemm, MatchesIm2colAndContractBitForBit) {
  const Geometry shapes[] = {
      {3, 17, 19, 3, 2, 1, 5},    // stem: 3 channels, stride 2, odd sizes
      {5, 9, 8, 3, 1, 1, 13},     // 3x3 stride 1, rows above one tile
      {40, 6, 7, 1, 1, 0, 12},    // 1x1
      {300, 4, 4, 1, 1, 0, 3},    // K = 300: two k blocks
      {30, 5, 5, 3, 1, 1, 33},    // K = 270, 33 rows
      {2, 33, 35, 7, 2, 3, 4},    // 7x7 stride 2 pad 3
      {64, 16, 16, 3, 1, 1, 64},  // the backbone's layer1 3x3 at a small size
      {6, 3, 40, 3, 1, 1, 7},     // wide rows: panels inside one output row
  };
  uint32_t seed = 500;
  for (const ConvVariant& v : kConv) {
    if (!isa_supported(v.isa)) continue;
    for (const Geometry& s : shapes) {
      for (int mode = 0; mode < 3; ++mode) {
        check(v, s, mode >= 1, mode == 2, ++seed, mode == 2);
        if (HasFatalFailure()) return;
      }
    }
  }
}

struct PackVariant {
  const char* name;
  ConvPackFn fn;
  Isa isa;
};

const PackVariant kPack[] = {
#define I2A_ENTRY(family, fn, isa) {#fn, fn, isa},
    I2A_CONV_PACK_KERNELS(I2A_ENTRY)
#undef I2A_ENTRY
};

// Every packer writes pack_conv_panel's floats (bit for bit, NaN and -0.0
// included) for every panel and k block of each geometry: panels inside
// one output row, across rows, across many short rows (width 3 < NR), the
// last partial panel, k blocks starting mid-kernel, padding on every side;
// cells after the panel untouched.
TEST(ConvGemm, VectorPackersGiveTheScalarPanels) {
  const Geometry shapes[] = {
      {3, 40, 37, 3, 1, 1, 1}, {5, 9, 8, 3, 1, 1, 1},   {2, 7, 3, 3, 1, 1, 1}, {4, 6, 5, 5, 1, 2, 1},
      {40, 6, 7, 1, 1, 0, 1},  {2, 20, 21, 7, 1, 3, 1}, {3, 17, 19, 3, 2, 1, 1}, {1, 3, 70, 3, 1, 1, 1},
      {2, 5, 9, 3, 1, 0, 1},   {30, 5, 5, 3, 1, 1, 1}};
  uint32_t seed = 900;
  for (const PackVariant& v : kPack) {
    if (!isa_supported(v.isa)) continue;
    for (const Geometry& s : shapes) {
      for (int64_t nr : {16, 32}) {
        ConvGemmArgs g;
        g.geo = ConvGeometry{s.cin, s.h, s.w, s.k, s.stride, s.pad};
        const int64_t K = s.cin * s.k * s.k;
        const int64_t P = g.geo.out_height() * g.geo.out_width();
        std::vector<float> x = random_vector(static_cast<size_t>(s.cin * s.h * s.w), ++seed);
        x[0] = -0.0f;
        x[x.size() / 2] = std::nanf("");
        g.x = x.data();
        for (int64_t p0 = 0; p0 < P; p0 += nr)
          for (int64_t k0 = 0; k0 < K; k0 += 37) {
            SCOPED_TRACE(std::string(v.name) + " cin=" + std::to_string(s.cin) + " " + std::to_string(s.h) + "x" +
                         std::to_string(s.w) + " k=" + std::to_string(s.k) + " s=" + std::to_string(s.stride) +
                         " pad=" + std::to_string(s.pad) + " nr=" + std::to_string(nr) + " p0=" + std::to_string(p0) +
                         " k0=" + std::to_string(k0) + " seed=" + std::to_string(seed));
            const int64_t nv = std::min(nr, P - p0), kc = std::min<int64_t>(37, K - k0);
            std::vector<float> want(static_cast<size_t>(kc * nr + 5), kGuard), got = want;
            pack_conv_panel(g, k0, kc, p0, nv, nr, want.data());
            v.fn(g, k0, kc, p0, nv, nr, got.data());
            ASSERT_EQ(std::memcmp(want.data(), got.data(), want.size() * sizeof(float)), 0);
          }
      }
    }
  }
}

TEST(ConvGemm, ListAndTableAgree) {
  int listed = 0;
  for (const ConvVariant& v : kConv) {
    listed += 1;
    EXPECT_NE(std::string(v.name).find(std::to_string(v.mr) + "x" + std::to_string(v.nr)), std::string::npos);
  }
  EXPECT_GE(listed, 1);
  ASSERT_TRUE(init_kernels_for(best_isa()).is_ok());
  bool found = false;
  for (const ConvVariant& v : kConv) found |= v.fn == kernel_table().conv_implicit.fn && v.nr == kernel_table().conv_implicit.nr;
  EXPECT_TRUE(found);
}

}  // namespace
}  // namespace i2a::kernels
