// GEMM variants against a naive loop: sizes below, at and above the register
// tile (4 x 8) and the FMA variant's K block (256), strides, bias per row /
// column, ReLU, and bit-identity of any split of the output (threads).
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "kernels/gemm/gemm.h"
#include "kernels/kernel_list.h"
#include "tests/kernels/kernel_test_util.h"

namespace i2a::kernels {
namespace {

using testing::bit_equal;
using testing::random_vector;

struct Problem {
  int64_t M, N, K, lda, ldb, ldc;
  std::vector<float> a, b, c, bias_n, bias_m;
};

Problem make_problem(int64_t M, int64_t N, int64_t K, uint32_t seed, int64_t pad = 0) {
  Problem p{M, N, K, K + pad, N + pad, N + pad, {}, {}, {}, {}, {}};
  p.a = random_vector(static_cast<size_t>(M * p.lda), seed);
  p.b = random_vector(static_cast<size_t>(K * p.ldb), seed + 1);
  p.c.assign(static_cast<size_t>(M * p.ldc), -7.0f);
  p.bias_n = random_vector(static_cast<size_t>(N), seed + 2);
  p.bias_m = random_vector(static_cast<size_t>(M), seed + 3);
  return p;
}

GemmArgs args_of(Problem& p, bool bias_cols, bool bias_rows, bool relu) {
  GemmArgs g;
  g.M = p.M;
  g.N = p.N;
  g.K = p.K;
  g.a = p.a.data();
  g.lda = p.lda;
  g.b = p.b.data();
  g.ldb = p.ldb;
  g.c = p.c.data();
  g.ldc = p.ldc;
  g.bias_n = bias_cols ? p.bias_n.data() : nullptr;
  g.bias_m = bias_rows ? p.bias_m.data() : nullptr;
  g.relu = relu;
  return g;
}

enum class Contract { kFloatSeq, kDouble, kFmaK256 };

// The documented per-element arithmetic, one element at a time.
float reference_element(const GemmArgs& g, int64_t m, int64_t n, Contract contract) {
  const float bias = g.bias_n ? g.bias_n[n] : (g.bias_m ? g.bias_m[m] : 0.0f);
  float v = 0.0f;
  if (contract == Contract::kFloatSeq) {
    float acc = 0.0f;
    for (int64_t k = 0; k < g.K; ++k) {
      const float prod = g.a[m * g.lda + k] * g.b[k * g.ldb + n];
      acc = acc + prod;
    }
    v = (g.bias_n || g.bias_m) ? acc + bias : acc;
  } else if (contract == Contract::kDouble) {
    double acc = 0.0;
    for (int64_t k = 0; k < g.K; ++k) acc += static_cast<double>(g.a[m * g.lda + k]) * static_cast<double>(g.b[k * g.ldb + n]);
    v = static_cast<float>((g.bias_n || g.bias_m) ? acc + static_cast<double>(bias) : acc);
  } else {
    float c = bias;
    for (int64_t k0 = 0; k0 < g.K; k0 += 256) {
      float acc = 0.0f;
      for (int64_t k = k0; k < std::min<int64_t>(g.K, k0 + 256); ++k)
        acc = std::fma(g.a[m * g.lda + k], g.b[k * g.ldb + n], acc);
      c = c + acc;
    }
    v = c;
  }
  return (g.relu && v < 0.0f) ? 0.0f : v;
}

bool cpu_has_fma() {
#if defined(__x86_64__)
  return __builtin_cpu_supports("fma");
#else
  return false;
#endif
}

struct Variant {
  const char* name;
  GemmFn fn;
  Contract contract;
};

const Variant kVariants[] = {
    {"gemm_f32_scalar", gemm_f32_scalar, Contract::kFloatSeq},
    {"gemm_f32_acc64_scalar", gemm_f32_acc64_scalar, Contract::kDouble},
    {"gemm_f32_fma_k256_scalar", gemm_f32_fma_k256_scalar, Contract::kFmaK256},
#if defined(__x86_64__)
    {"gemm_f32_fma_k256_fma3", gemm_f32_fma_k256_fma3, Contract::kFmaK256},
#endif
};

TEST(Gemm, KernelListNamesEveryVariant) {
  // The X-macro list (shared with benchmarks) and this test's table agree.
  int listed = 0;
#define I2A_COUNT(family, fn, isa) ++listed;
  I2A_GEMM_KERNELS(I2A_COUNT)
#undef I2A_COUNT
#if defined(__x86_64__)
  EXPECT_EQ(listed, 4);
#else
  EXPECT_EQ(listed, 3);
#endif
}

TEST(Gemm, MatchesDocumentedArithmeticBitForBit) {
  const int64_t sizes[] = {1, 3, 4, 5, 7, 8, 9, 15, 16, 17, 33};
  const int64_t ks[] = {1, 2, 15, 16, 120, 255, 256, 257, 600};
  uint32_t seed = 1;
  for (const Variant& v : kVariants) {
    if (std::string(v.name) == "gemm_f32_fma_k256_fma3" && !cpu_has_fma()) continue;
    for (int64_t M : sizes)
      for (int64_t N : sizes)
        for (int64_t K : ks) {
          if (M * N * K > 40000 && K != 257) continue;
          for (int mode = 0; mode < 4; ++mode) {
            ++seed;
            SCOPED_TRACE(std::string(v.name) + " M=" + std::to_string(M) + " N=" + std::to_string(N) + " K=" +
                         std::to_string(K) + " mode=" + std::to_string(mode) + " seed=" + std::to_string(seed));
            Problem p = make_problem(M, N, K, seed, mode == 3 ? 3 : 0);
            GemmArgs g = args_of(p, mode == 1, mode == 2, mode >= 2);
            v.fn(g, {0, M, 0, N});
            for (int64_t m = 0; m < M; ++m)
              for (int64_t n = 0; n < N; ++n) {
                const float want = reference_element(g, m, n, v.contract);
                const float got = p.c[static_cast<size_t>(m * p.ldc + n)];
                ASSERT_EQ(std::memcmp(&want, &got, 4), 0) << "element (" << m << ", " << n << "): " << got << " vs " << want;
              }
            // Padding columns of C are untouched.
            for (int64_t m = 0; m < M; ++m)
              for (int64_t n = N; n < p.ldc; ++n) ASSERT_EQ(p.c[static_cast<size_t>(m * p.ldc + n)], -7.0f);
          }
        }
  }
}

TEST(Gemm, AnySplitOfTheOutputGivesTheSameBits) {
  for (const Variant& v : kVariants) {
    if (std::string(v.name) == "gemm_f32_fma_k256_fma3" && !cpu_has_fma()) continue;
    SCOPED_TRACE(v.name);
    Problem whole = make_problem(37, 29, 300, 77);
    GemmArgs g = args_of(whole, true, false, true);
    v.fn(g, {0, 37, 0, 29});
    for (int64_t split_m : {1, 4, 13, 36})
      for (int64_t split_n : {3, 8, 28}) {
        Problem parts = make_problem(37, 29, 300, 77);
        GemmArgs h = args_of(parts, true, false, true);
        v.fn(h, {0, split_m, 0, split_n});
        v.fn(h, {0, split_m, split_n, 29});
        v.fn(h, {split_m, 37, 0, split_n});
        v.fn(h, {split_m, 37, split_n, 29});
        ASSERT_TRUE(bit_equal(whole.c, parts.c)) << "split at m=" << split_m << " n=" << split_n;
      }
  }
}

TEST(Gemm, PrecisionAgainstDoubleReference) {
  // Float accumulation stays within a few ulp-scale errors of the exact sum;
  // the double variant is (almost always) the correctly rounded value.
  Problem p = make_problem(16, 24, 1080, 5);
  std::vector<double> exact(static_cast<size_t>(16 * 24));
  for (int64_t m = 0; m < 16; ++m)
    for (int64_t n = 0; n < 24; ++n) {
      double acc = 0;
      for (int64_t k = 0; k < 1080; ++k) acc += static_cast<double>(p.a[m * p.lda + k]) * static_cast<double>(p.b[k * p.ldb + n]);
      exact[static_cast<size_t>(m * 24 + n)] = acc;
    }
  for (const Variant& v : kVariants) {
    if (std::string(v.name) == "gemm_f32_fma_k256_fma3" && !cpu_has_fma()) continue;
    Problem q = make_problem(16, 24, 1080, 5);
    GemmArgs g = args_of(q, false, false, false);
    v.fn(g, {0, 16, 0, 24});
    const double err = testing::max_rel_error(q.c, exact);
    EXPECT_LT(err, v.contract == Contract::kDouble ? 1e-7 : 2e-6) << v.name;
  }
}

}  // namespace
}  // namespace i2a::kernels
