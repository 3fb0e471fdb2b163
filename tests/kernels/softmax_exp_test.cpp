// The head's unnormalised softmax (softmax_exp.h): the FMA exponential
// against std::exp, the scalar kernel against its definition (the e_j and
// the 16-lane float sum, computed here independently), and every vector
// variant this CPU runs against the scalar kernel bit for bit (row lengths
// below / at / above 16 and the vector widths, the policy's 411 and 2048,
// strides with guard cells, row sub-ranges, ±0 maxima, arguments below -87).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "kernels/attention/exp_nonpositive_fma.h"
#include "kernels/attention/softmax_exp.h"
#include "kernels/dispatch.h"
#include "kernels/kernel_list.h"
#include "tests/kernels/kernel_test_util.h"

namespace i2a::kernels {
namespace {

using testing::random_vector;

struct SoftmaxExpVariant {
  const char* name;
  SoftmaxExpFn fn;
  Isa isa;
};

const SoftmaxExpVariant kVariants[] = {
#define I2A_ENTRY(family, fn, isa) {#fn, fn, isa},
    I2A_SOFTMAX_EXP_KERNELS(I2A_ENTRY)
#undef I2A_ENTRY
};

double D(float x) { return static_cast<double>(x); }

TEST(ExpNonpositiveFma, WithinTwoUlpOverTheWholeRange) {
  double worst_ulp = 0;
  for (float x = 0.0f; x > -87.0f; x = std::nextafter(x, -100.0f) - 1e-4f * std::abs(x) - 1e-30f) {
    const double want = std::exp(D(x));
    const float got = exp_nonpositive_fma(x);
    const double ulp = D(std::nextafter(static_cast<float>(want), 1e30f) - static_cast<float>(want));
    worst_ulp = std::max(worst_ulp, std::abs(D(got) - want) / ulp);
  }
  std::printf("exp_nonpositive_fma: worst error %.3f ulp\n", worst_ulp);
  EXPECT_LE(worst_ulp, 2.0);
  EXPECT_EQ(exp_nonpositive_fma(0.0f), 1.0f);
  EXPECT_EQ(exp_nonpositive_fma(-100.0f), 0.0f);
  EXPECT_EQ(exp_nonpositive_fma(-std::numeric_limits<float>::infinity()), 0.0f);
}

TEST(SoftmaxExp, ScalarKernelIsItsDefinition) {
  for (int64_t n : {1, 3, 15, 16, 17, 33, 411, 2048}) {
    SCOPED_TRACE("n=" + std::to_string(n));
    const int64_t rows = 3;
    std::vector<float> x = random_vector(static_cast<size_t>(rows * n), static_cast<uint32_t>(n), 4.0f);
    std::vector<float> y = x, inv(rows, -1.0f);
    softmax_exp_f32_fma_lanes16_scalar(y.data(), n, n, 0, rows, inv.data());
    for (int64_t r = 0; r < rows; ++r) {
      const float* xr = x.data() + r * n;
      float mx = xr[0];
      for (int64_t j = 1; j < n; ++j) mx = std::max(mx, xr[j]);
      float lane[16] = {};
      double exact = 0;
      for (int64_t j = 0; j < n; ++j) {
        const float e = exp_nonpositive_fma(xr[j] - mx);
        ASSERT_EQ(y[static_cast<size_t>(r * n + j)], e) << "j " << j;
        lane[j % 16] += e;
        exact += std::exp(D(xr[j]) - D(mx));
      }
      const float s = (((lane[0] + lane[8]) + (lane[4] + lane[12])) + ((lane[2] + lane[10]) + (lane[6] + lane[14]))) +
                      (((lane[1] + lane[9]) + (lane[5] + lane[13])) + ((lane[3] + lane[11]) + (lane[7] + lane[15])));
      ASSERT_EQ(inv[static_cast<size_t>(r)], 1.0f / s);
      // The float sum of n terms in 16 lanes: within (n / 16 + 4) roundings.
      EXPECT_NEAR(1.0 / D(inv[static_cast<size_t>(r)]), exact, exact * 6e-8 * (D(static_cast<float>(n)) / 16 + 6));
    }
  }
}

TEST(SoftmaxExp, VectorVariantsEqualScalarBitForBit) {
  const int64_t lengths[] = {1, 2, 3, 4, 5, 7, 8, 9, 15, 16, 17, 31, 32, 33, 47, 48, 49, 64, 411, 2048};
  uint32_t seed = 90;
  int checked = 0;
  for (const SoftmaxExpVariant& v : kVariants) {
    if (!isa_supported(v.isa)) continue;
    for (int64_t n : lengths)
      for (int64_t rows : {1, 2, 9}) {
        ++seed;
        const int64_t ld = n + static_cast<int64_t>(seed % 3);
        const float scale = seed % 2 == 0 ? 1.0f : 30.0f;  // 30: many exponents below -87 (zeros)
        SCOPED_TRACE(std::string(v.name) + " n=" + std::to_string(n) + " rows=" + std::to_string(rows) +
                     " ld=" + std::to_string(ld) + " seed=" + std::to_string(seed));
        std::vector<float> x = random_vector(static_cast<size_t>(rows * ld + 3), seed, scale);
        if (n >= 3) {
          x[0] = 0.0f;  // ±0 as the maximum of row 0
          x[2] = -0.0f;
          for (int64_t j = 3; j < n; ++j) x[static_cast<size_t>(j)] = -std::abs(x[static_cast<size_t>(j)]);
        }
        std::vector<float> want = x, got = x;
        const float guard = 7.0f;
        std::vector<float> inv_want(static_cast<size_t>(rows + 1), guard), inv_got(static_cast<size_t>(rows + 1), guard);
        const int64_t r0 = rows > 2 ? 1 : 0;
        softmax_exp_f32_fma_lanes16_scalar(want.data(), n, ld, r0, rows, inv_want.data());
        v.fn(got.data(), n, ld, r0, rows, inv_got.data());
        for (size_t i = 0; i < x.size(); ++i)
          ASSERT_EQ(std::memcmp(&want[i], &got[i], 4), 0) << "index " << i << ": " << got[i] << " vs " << want[i];
        for (size_t i = 0; i < inv_got.size(); ++i)
          ASSERT_EQ(std::memcmp(&inv_want[i], &inv_got[i], 4), 0) << "inv_sum " << i << ": " << inv_got[i] << " vs "
                                                                  << inv_want[i];
        // Rows outside the range and the guard after the last row untouched.
        if (r0 > 0) {
          EXPECT_EQ(inv_got[0], guard);
        }
        EXPECT_EQ(inv_got[static_cast<size_t>(rows)], guard);
        ++checked;
      }
  }
  EXPECT_GT(checked, 0);
}

}  // namespace
}  // namespace i2a::kernels
