// Packed GEMM variants (every entry of I2A_PACKED_GEMM_KERNELS that this CPU
// runs; AVX2 is exercised on AVX-512 machines too) against the fma_k256
// contract computed element by element from the unpacked operands, bit for
// bit: M, N, K below / at / above every tile (MR, NR) and the 256-k block,
// partial panels, row strides, bias, ReLU, -0.0 and NaN propagation, guard
// bands around C, and any NR-aligned split of the output. Seeds are printed
// on failure.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "kernels/dispatch.h"
#include "kernels/gemm/packed_gemm.h"
#include "kernels/kernel_list.h"
#include "tests/kernels/kernel_test_util.h"

namespace i2a::kernels {
namespace {

using testing::random_vector;

struct PackedVariant {
  const char* name;
  PackedGemmFn fn;
  Isa isa;
  int64_t mr, nr;
};

const PackedVariant kPacked[] = {
#define I2A_ENTRY(family, fn, isa, mr, nr) {#fn, fn, isa, mr, nr},
    I2A_PACKED_GEMM_KERNELS(I2A_ENTRY)
#undef I2A_ENTRY
};

constexpr float kGuard = -7.25f;

// C = bias(or 0); per 256-k block an FMA chain from 0; c + acc; ReLU.
float contract_element(const float* a, int64_t lda, const float* w, int64_t ldw, const float* bias, bool relu,
                       int64_t K, int64_t m, int64_t n) {
  float c = bias != nullptr ? bias[n] : 0.0f;
  for (int64_t k0 = 0; k0 < K; k0 += 256) {
    float acc = 0.0f;
    for (int64_t k = k0; k < std::min<int64_t>(K, k0 + 256); ++k) acc = std::fma(a[m * lda + k], w[n * ldw + k], acc);
    c = c + acc;
  }
  return (relu && c < 0.0f) ? 0.0f : c;
}

struct Case {
  int64_t M, N, K, pad;
  bool bias, relu;
  uint32_t seed;
};

std::string describe(const PackedVariant& v, const Case& c) {
  return std::string(v.name) + " M=" + std::to_string(c.M) + " N=" + std::to_string(c.N) + " K=" +
         std::to_string(c.K) + " pad=" + std::to_string(c.pad) + " bias=" + std::to_string(c.bias) +
         " relu=" + std::to_string(c.relu) + " seed=" + std::to_string(c.seed);
}

// Runs one case over the ranges given (each n_begin NR-aligned) and checks
// every element of C, including the guard band and the untouched padding.
void check_case(const PackedVariant& v, const Case& c, std::initializer_list<GemmRange> ranges) {
  SCOPED_TRACE(describe(v, c));
  const int64_t lda = c.K + c.pad, ldw = c.K + c.pad, ldc = c.N + c.pad + 1;
  std::vector<float> a = random_vector(static_cast<size_t>(std::max<int64_t>(c.M * lda, 1)), c.seed);
  // W is N x K (a Linear weight); B = W^T.
  std::vector<float> w = random_vector(static_cast<size_t>(std::max<int64_t>(c.N * ldw, 1)), c.seed + 1);
  std::vector<float> bias = random_vector(static_cast<size_t>(c.N), c.seed + 2);
  if (c.M * lda > 2 && c.N * ldw > 2) {
    a[1] = -0.0f;  // signed zeros and a NaN pass through as in the scalar code
    w[0] = 0.0f;
    if (c.M > 2) a[2 * lda] = std::numeric_limits<float>::quiet_NaN();
  }
  std::vector<float> packed(static_cast<size_t>(std::max<int64_t>(packed_b_floats(c.K, c.N, v.nr), 1)) + 16, kGuard);
  pack_b_from_rows(w.data(), ldw, c.N, c.K, v.nr, packed.data());
  // Guard rows above and below C.
  const int64_t guard_rows = 2;
  std::vector<float> cbuf(static_cast<size_t>((c.M + 2 * guard_rows) * ldc), kGuard);
  PackedGemmArgs g;
  g.M = c.M;
  g.N = c.N;
  g.K = c.K;
  g.a = a.data();
  g.lda = lda;
  g.bp = packed.data();
  g.c = cbuf.data() + guard_rows * ldc;
  g.ldc = ldc;
  g.bias_n = c.bias ? bias.data() : nullptr;
  g.relu = c.relu;
  for (const GemmRange& r : ranges) v.fn(g, r);
  for (int64_t row = 0; row < c.M + 2 * guard_rows; ++row)
    for (int64_t col = 0; col < ldc; ++col) {
      const float got = cbuf[static_cast<size_t>(row * ldc + col)];
      const int64_t m = row - guard_rows;
      if (m < 0 || m >= c.M || col >= c.N) {
        ASSERT_EQ(std::memcmp(&got, &kGuard, 4), 0) << "guard cell (" << m << ", " << col << ") overwritten";
        continue;
      }
      const float want = contract_element(a.data(), lda, w.data(), ldw, g.bias_n, c.relu, c.K, m, col);
      ASSERT_EQ(std::memcmp(&want, &got, 4), 0) << "element (" << m << ", " << col << "): " << got << " vs " << want;
    }
}

bool runnable(const PackedVariant& v) { return isa_supported(v.isa); }

TEST(PackedGemm, ListHasPortableAndIsaVariants) {
  int portable = 0, isa = 0;
  for (const PackedVariant& v : kPacked) (v.isa == Isa::kScalar ? portable : isa) += 1;
  EXPECT_EQ(portable, 2);
#if defined(__x86_64__) || defined(__aarch64__)
  EXPECT_GE(isa, 2);
#endif
  for (const PackedVariant& v : kPacked) {
    const std::string name = v.name;
    EXPECT_NE(name.find(std::to_string(v.mr) + "x" + std::to_string(v.nr)), std::string::npos) << name;
    EXPECT_NE(name.find(isa_name(v.isa)), std::string::npos) << name;
    if (!runnable(v)) std::printf("note: %s not run (CPU lacks %s)\n", v.name, isa_name(v.isa));
  }
}

TEST(PackedGemm, MatchesContractBitForBitAroundEveryTile) {
  uint32_t seed = 100;
  for (const PackedVariant& v : kPacked) {
    if (!runnable(v)) continue;
    const int64_t ms[] = {1, v.mr - 1, v.mr, v.mr + 1, 2 * v.mr + 3};
    const int64_t ns[] = {1, v.nr - 1, v.nr, v.nr + 1, 2 * v.nr + 5};
    const int64_t ks[] = {0, 1, 15, 120, 255, 256, 257, 513};
    for (int64_t M : ms)
      for (int64_t N : ns)
        for (int64_t K : ks) {
          if (M < 1 || N < 1) continue;
          const int mode = static_cast<int>(seed % 4);
          const Case c{M, N, K, mode == 3 ? 5 : 0, mode >= 1, mode >= 2, ++seed};
          check_case(v, c, {{0, M, 0, N}});
          if (HasFatalFailure()) return;
        }
  }
}

TEST(PackedGemm, PolicyShapesAndSplits) {
  for (const PackedVariant& v : kPacked) {
    if (!runnable(v)) continue;
    // 411 x 360 x 120 (self-attention q|k|v), split like the worker pool:
    // by rows, and by columns at a panel boundary.
    check_case(v, {411, 360, 120, 0, true, false, 7}, {{0, 200, 0, 360}, {200, 411, 0, 360}});
    if (HasFatalFailure()) return;
    // The engine's split at a multiple of the row tile (nn_ops row_split).
    const int64_t msplit = 411 / 2 / v.mr * v.mr;
    check_case(v, {411, 120, 120, 0, true, true, 10}, {{0, msplit, 0, 120}, {msplit, 411, 0, 120}});
    if (HasFatalFailure()) return;
    const int64_t nsplit = (360 / v.nr / 2) * v.nr;
    check_case(v, {411, 360, 120, 0, true, true, 8}, {{0, 411, 0, nsplit}, {0, 411, nsplit, 360}});
    if (HasFatalFailure()) return;
    // Attention values: 411 keys, head dim 15 (partial panel), a K of two blocks.
    check_case(v, {37, 15, 411, 3, false, false, 9}, {{0, 37, 0, 15}});
    if (HasFatalFailure()) return;
  }
}

TEST(PackedGemm, PackFromColumnsEqualsPackFromRows) {
  const int64_t K = 19, N = 37;
  std::vector<float> w = random_vector(static_cast<size_t>(N * K), 3);  // N x K
  std::vector<float> b(static_cast<size_t>(K * N));                      // K x N = W^T
  for (int64_t k = 0; k < K; ++k)
    for (int64_t n = 0; n < N; ++n) b[static_cast<size_t>(k * N + n)] = w[static_cast<size_t>(n * K + k)];
  for (int64_t nr : {8, 16, 32}) {
    std::vector<float> p1(static_cast<size_t>(packed_b_floats(K, N, nr))), p2(p1.size(), 1.0f);
    pack_b_from_rows(w.data(), K, N, K, nr, p1.data());
    pack_b_from_cols(b.data(), N, K, N, nr, p2.data());
    EXPECT_TRUE(testing::bit_equal(p1, p2)) << "nr=" << nr;
  }
}

TEST(PackedGemm, TableUsesTheIsaVariants) {
  for (Isa isa : {Isa::kScalar, Isa::kAvx2, Isa::kAvx512, Isa::kNeon}) {
    if (!isa_supported(isa)) continue;
    ASSERT_TRUE(init_kernels_for(isa).is_ok());
    const KernelTable& t = kernel_table();
    EXPECT_EQ(t.isa, isa);
    bool wide = false, narrow = false;
    for (const PackedVariant& v : kPacked) {
      if (v.isa != isa) continue;
      wide |= v.fn == t.gemm_packed.fn && v.nr == t.gemm_packed.nr && v.mr == t.gemm_packed.mr;
      narrow |= v.fn == t.gemm_packed_narrow.fn && v.nr == t.gemm_packed_narrow.nr && v.mr == t.gemm_packed_narrow.mr;
    }
    EXPECT_TRUE(wide && narrow) << isa_name(isa);
  }
  ASSERT_TRUE(init_kernels_for(best_isa()).is_ok());
}

}  // namespace
}  // namespace i2a::kernels
