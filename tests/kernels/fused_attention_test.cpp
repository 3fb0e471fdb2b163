// Fused attention (fused_attention.h): the scalar kernel gives the bits of
// the unfused head path it replaces (portable packed GEMM q k^T,
// softmax_exp, packed GEMM P v, 1/sum on the outputs), and is close to
// exact attention; every vector variant this CPU runs gives the scalar
// kernel's bits: rows below / at / above every row tile, keys below / at /
// above the 8-key score group, the 16 sum lanes and the 256-key value block,
// head dims 1 … 16 (15 is the policy's), strides, row sub-ranges, guard
// cells around the output and after the scratch, ±0 maxima (zero queries),
// exponents below -87. Seeds and shapes are printed on failure.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "kernels/attention/fused_attention.h"
#include "kernels/attention/softmax_exp.h"
#include "kernels/dispatch.h"
#include "kernels/gemm/packed_gemm.h"
#include "kernels/kernel_list.h"
#include "tests/kernels/kernel_test_util.h"

namespace i2a::kernels {
namespace {

using testing::random_vector;

struct FusedVariant {
  const char* name;
  FusedAttentionFn fn;
  Isa isa;
  int rows;
};

const FusedVariant kVariants[] = {
#define I2A_ENTRY(family, fn, isa, rows) {#fn, fn, isa, rows},
    I2A_FUSED_ATTENTION_KERNELS(I2A_ENTRY)
#undef I2A_ENTRY
};

constexpr float kGuard = -12345.0f;

// One head's operands with row strides wider than the head (as in the
// engine, where a head is a column slice of q / [k | v]).
struct Case {
  int64_t rows, keys, hd;
  int64_t ldq, ldk, ldv, ldo;
  std::vector<float> q, k, v;

  Case(int64_t rows_, int64_t keys_, int64_t hd_, uint32_t seed, float scale)
      : rows(rows_), keys(keys_), hd(hd_), ldq(hd_ + 5), ldk(2 * hd_ + 1), ldv(hd_ + 2), ldo(hd_ + 3) {
    q = random_vector(static_cast<size_t>(rows * ldq), seed, scale);
    k = random_vector(static_cast<size_t>(keys * ldk), seed + 1000, 1.0f);
    v = random_vector(static_cast<size_t>(keys * ldv), seed + 2000, 1.0f);
    if (rows > 1) {  // row 1: a zero query, every score ±0 (a ±0 maximum)
      for (int64_t d = 0; d < hd; ++d) q[static_cast<size_t>(ldq + d)] = d % 2 == 0 ? 0.0f : -0.0f;
    }
  }
  FusedAttentionArgs args(float* out) const {
    FusedAttentionArgs a;
    a.rows = rows;
    a.keys = keys;
    a.head_dim = hd;
    a.q = q.data();
    a.ldq = ldq;
    a.k = k.data();
    a.ldk = ldk;
    a.v = v.data();
    a.ldv = ldv;
    a.out = out;
    a.ldo = ldo;
    return a;
  }
  std::vector<float> output() const { return std::vector<float>(static_cast<size_t>(rows * ldo + 4), kGuard); }
};

// Runs fn on rows [r0, r1) with a guarded scratch; checks the guard.
std::vector<float> run(FusedAttentionFn fn, const Case& c, int64_t r0, int64_t r1) {
  std::vector<float> out = c.output();
  const size_t scratch_floats = static_cast<size_t>(fused_attention_scratch_floats(c.keys));
  std::vector<float> scratch(scratch_floats + 16, kGuard);
  fn(c.args(out.data()), r0, r1, scratch.data());
  for (size_t i = scratch_floats; i < scratch.size(); ++i) EXPECT_EQ(scratch[i], kGuard) << "scratch overrun at " << i;
  return out;
}

// The unfused head path (runtime attention() with the deferred softmax,
// portable kernels), for rows [0, rows).
std::vector<float> unfused(const Case& c) {
  std::vector<float> kp(static_cast<size_t>(packed_b_floats(c.hd, c.keys, 16)));
  std::vector<float> vp(static_cast<size_t>(packed_b_floats(c.keys, c.hd, 8)));
  pack_b_from_rows(c.k.data(), c.ldk, c.keys, c.hd, 16, kp.data());
  pack_b_from_cols(c.v.data(), c.ldv, c.keys, c.hd, 8, vp.data());
  std::vector<float> scores(static_cast<size_t>(c.rows * c.keys)), inv(static_cast<size_t>(c.rows));
  PackedGemmArgs g;
  g.M = c.rows;
  g.N = c.keys;
  g.K = c.hd;
  g.a = c.q.data();
  g.lda = c.ldq;
  g.bp = kp.data();
  g.c = scores.data();
  g.ldc = c.keys;
  gemm_f32_fma_k256_packed_4x16_scalar(g, {0, c.rows, 0, c.keys});
  softmax_exp_f32_fma_lanes16_scalar(scores.data(), c.keys, c.keys, 0, c.rows, inv.data());
  std::vector<float> out = c.output();
  PackedGemmArgs p;
  p.M = c.rows;
  p.N = c.hd;
  p.K = c.keys;
  p.a = scores.data();
  p.lda = c.keys;
  p.bp = vp.data();
  p.c = out.data();
  p.ldc = c.ldo;
  gemm_f32_fma_k256_packed_4x8_scalar(p, {0, c.rows, 0, c.hd});
  for (int64_t r = 0; r < c.rows; ++r)
    for (int64_t i = 0; i < c.hd; ++i) out[static_cast<size_t>(r * c.ldo + i)] *= inv[static_cast<size_t>(r)];
  return out;
}

void expect_bits(const std::vector<float>& want, const std::vector<float>& got) {
  ASSERT_EQ(want.size(), got.size());
  for (size_t i = 0; i < want.size(); ++i)
    ASSERT_EQ(std::memcmp(&want[i], &got[i], sizeof(float)), 0) << "index " << i << ": " << got[i] << " vs "
                                                                << want[i];
}

// Rows outside [r0, r1), the columns beyond the head and the tail untouched.
void expect_guards(const Case& c, const std::vector<float>& out, int64_t r0, int64_t r1) {
  for (int64_t r = 0; r < c.rows; ++r)
    for (int64_t i = 0; i < c.ldo; ++i) {
      const bool written = r >= r0 && r < r1 && i < c.hd;
      if (!written) {
        ASSERT_EQ(out[static_cast<size_t>(r * c.ldo + i)], kGuard) << "row " << r << " col " << i;
      }
    }
  for (size_t i = static_cast<size_t>(c.rows * c.ldo); i < out.size(); ++i) ASSERT_EQ(out[i], kGuard);
}

std::string describe(const char* name, const Case& c, uint32_t seed) {
  return std::string(name) + " rows=" + std::to_string(c.rows) + " keys=" + std::to_string(c.keys) +
         " hd=" + std::to_string(c.hd) + " seed=" + std::to_string(seed);
}

TEST(FusedAttention, ScalarGivesTheUnfusedHeadPathsBits) {
  const int64_t shapes[][3] = {{411, 411, 15}, {1, 2048, 15}, {17, 257, 15}, {3, 1, 15}, {5, 16, 16},
                               {2, 33, 1},     {9, 513, 8},   {6, 255, 15},  {4, 256, 7}};
  uint32_t seed = 300;
  for (const auto& sh : shapes) {
    ++seed;
    const Case c(sh[0], sh[1], sh[2], seed, seed % 2 == 0 ? 1.0f : 12.0f);
    SCOPED_TRACE(describe("scalar", c, seed));
    const std::vector<float> got = run(attention_f32_fused_softmax_exp_1row_scalar, c, 0, c.rows);
    expect_bits(unfused(c), got);
    expect_guards(c, got, 0, c.rows);
  }
}

TEST(FusedAttention, ScalarIsCloseToExactAttention) {
  uint32_t seed = 500;
  for (int64_t keys : {1, 15, 411, 2048}) {
    ++seed;
    const Case c(5, keys, 15, seed, 3.0f);
    SCOPED_TRACE(describe("scalar", c, seed));
    const std::vector<float> got = run(attention_f32_fused_softmax_exp_1row_scalar, c, 0, c.rows);
    for (int64_t r = 0; r < c.rows; ++r) {
      std::vector<double> s(static_cast<size_t>(keys));
      double mx = -1e300, sum = 0;
      for (int64_t j = 0; j < keys; ++j) {
        double acc = 0;
        for (int64_t d = 0; d < c.hd; ++d)
          acc += static_cast<double>(c.q[static_cast<size_t>(r * c.ldq + d)]) *
                 static_cast<double>(c.k[static_cast<size_t>(j * c.ldk + d)]);
        s[static_cast<size_t>(j)] = acc;
        mx = std::max(mx, acc);
      }
      for (double& x : s) sum += (x = std::exp(x - mx));
      for (int64_t i = 0; i < c.hd; ++i) {
        double want = 0, mag = 0;
        for (int64_t j = 0; j < keys; ++j) {
          const double t = s[static_cast<size_t>(j)] * static_cast<double>(c.v[static_cast<size_t>(j * c.ldv + i)]);
          want += t;
          mag += std::abs(t);
        }
        // Scores are rounded once per FMA (15 here) and the exponential
        // amplifies their error by |s|: a bound relative to sum |p v|.
        EXPECT_NEAR(static_cast<double>(got[static_cast<size_t>(r * c.ldo + i)]), want / sum, 2e-5 * mag / sum)
            << "row " << r << " col " << i;
      }
    }
  }
}

TEST(FusedAttention, VectorVariantsEqualScalarBitForBit) {
  const int64_t row_counts[] = {1, 2, 3, 4, 5, 7, 8, 9, 15, 16, 17, 33};
  const int64_t key_counts[] = {1, 2, 7, 8, 9, 15, 16, 17, 31, 255, 256, 257, 411};
  const int64_t head_dims[] = {15, 16, 1, 8, 9};
  uint32_t seed = 700;
  int checked = 0;
  for (const FusedVariant& var : kVariants) {
    if (var.isa == Isa::kScalar || !isa_supported(var.isa)) continue;
    for (int64_t hd : head_dims)
      for (int64_t rows : row_counts)
        for (int64_t keys : key_counts) {
          ++seed;
          const Case c(rows, keys, hd, seed, seed % 3 == 0 ? 30.0f : 2.0f);  // 30: exponents below -87
          SCOPED_TRACE(describe(var.name, c, seed));
          const int64_t r0 = rows > 4 ? 1 : 0;  // a sub-range not starting at a tile
          const int64_t r1 = rows > 8 ? rows - 1 : rows;
          const std::vector<float> want = run(attention_f32_fused_softmax_exp_1row_scalar, c, r0, r1);
          const std::vector<float> got = run(var.fn, c, r0, r1);
          expect_bits(want, got);
          expect_guards(c, got, r0, r1);
          ++checked;
        }
  }
  std::printf("fused attention: %d vector cases checked\n", checked);
}

TEST(FusedAttention, PolicyShapesAndSplitsGiveTheScalarBits) {
  // The head's self-attention (411 tokens), its cross-attention (2048
  // context tokens), and a split of the rows as two threads make it.
  const int64_t shapes[][3] = {{411, 411, 15}, {1, 2048, 15}, {19, 2048, 15}, {40, 513, 16}};
  uint32_t seed = 900;
  for (const FusedVariant& var : kVariants) {
    if (!isa_supported(var.isa)) continue;
    for (const auto& sh : shapes) {
      ++seed;
      const Case c(sh[0], sh[1], sh[2], seed, 4.0f);
      SCOPED_TRACE(describe(var.name, c, seed));
      const std::vector<float> want = run(attention_f32_fused_softmax_exp_1row_scalar, c, 0, c.rows);
      const std::vector<float> got = run(var.fn, c, 0, c.rows);
      expect_bits(want, got);
      const int64_t mid = c.rows * 3 / 7;
      std::vector<float> split = run(var.fn, c, 0, mid);
      const std::vector<float> rest = run(var.fn, c, mid, c.rows);
      for (int64_t r = mid; r < c.rows; ++r)
        std::memcpy(&split[static_cast<size_t>(r * c.ldo)], &rest[static_cast<size_t>(r * c.ldo)],
                    static_cast<size_t>(c.hd) * sizeof(float));
      expect_bits(want, split);
    }
  }
}

TEST(FusedAttention, TableHoldsTheIsasVariant) {
  for (const FusedVariant& var : kVariants) {
    if (!isa_supported(var.isa)) continue;
    ASSERT_TRUE(init_kernels_for(var.isa).is_ok());
    const FusedAttention& f = kernel_table().attention_fused;
    EXPECT_EQ(f.fn, var.fn) << var.name;
    EXPECT_EQ(f.rows, var.rows) << var.name;
  }
  ASSERT_TRUE(init_kernels_for(best_isa()).is_ok());
}

}  // namespace
}  // namespace i2a::kernels
