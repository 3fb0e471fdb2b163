// Vector variants of the elementwise kernels (kernel_list.h) against their
// scalar reference, bit for bit: every variant this CPU runs, row lengths
// below / at / above the vector width and the policy's (411, 2048), row
// strides with guard cells, sub-ranges of rows, ±0 ties and large ranges.
// Seeds are printed on failure.
#include <gtest/gtest.h>

#include <string>

#include "kernels/dispatch.h"
#include "kernels/norm/layernorm.h"
#include "kernels/kernel_list.h"
#include "tests/kernels/kernel_test_util.h"

namespace i2a::kernels {
namespace {

using testing::random_vector;

struct SoftmaxVariant {
  const char* name;
  SoftmaxFn fn;
  Isa isa;
};

const SoftmaxVariant kSoftmax[] = {
#define I2A_ENTRY(family, fn, isa) {#fn, fn, isa},
    I2A_SOFTMAX_KERNELS(I2A_ENTRY)
#undef I2A_ENTRY
};

TEST(VectorSoftmax, EqualsScalarBitForBit) {
  const int64_t lengths[] = {1, 2, 3, 4, 5, 7, 8, 9, 15, 16, 17, 31, 32, 33, 64, 411, 2048};
  uint32_t seed = 40;
  for (const SoftmaxVariant& v : kSoftmax) {
    if (!isa_supported(v.isa)) continue;
    for (int64_t n : lengths)
      for (int64_t rows : {1, 7, 8, 9, 19}) {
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
        const int64_t r0 = rows > 2 ? 1 : 0;
        softmax_rows_scalar(want.data(), n, ld, r0, rows);
        v.fn(got.data(), n, ld, r0, rows);
        for (size_t i = 0; i < x.size(); ++i)
          ASSERT_EQ(std::memcmp(&want[i], &got[i], 4), 0) << "index " << i << ": " << got[i] << " vs " << want[i];
      }
  }
}

// layernorm_scalar runs four rows' statistics together; each row must come
// out as when it is normalised alone (the one-row path).
TEST(LayerNormRows, FourRowBlocksEqualSingleRows) {
  for (int64_t n : {1, 7, 120, 480}) {
    for (int64_t rows : {1, 4, 5, 11}) {
      const uint32_t seed = static_cast<uint32_t>(n * 100 + rows);
      SCOPED_TRACE("n=" + std::to_string(n) + " rows=" + std::to_string(rows) + " seed=" + std::to_string(seed));
      const std::vector<float> x = random_vector(static_cast<size_t>(n * rows), seed, 3.0f);
      const std::vector<float> gamma = random_vector(static_cast<size_t>(n), seed + 1);
      const std::vector<float> beta = random_vector(static_cast<size_t>(n), seed + 2);
      std::vector<float> whole(x.size()), single(x.size());
      layernorm_scalar(x.data(), n, gamma.data(), beta.data(), 1e-5f, whole.data(), 0, rows);
      for (int64_t r = 0; r < rows; ++r) layernorm_scalar(x.data(), n, gamma.data(), beta.data(), 1e-5f, single.data(), r, r + 1);
      EXPECT_TRUE(testing::bit_equal(whole, single));
    }
  }
}

}  // namespace
}  // namespace i2a::kernels
