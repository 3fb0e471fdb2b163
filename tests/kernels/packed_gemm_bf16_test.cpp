// bf16 packed GEMM (kernels/gemm/packed_gemm_bf16.h, the opt-in bf16 mode):
// the conversion's rounding and special values; the scalar reference within
// the stated bound of the float32 product and within float rounding of the
// exact bf16 dot product; every variant this CPU runs (AVX512-BF16 needs
// avx512_bf16) against the scalar reference bit for bit: M, N, K below / at
// / above the tile (12 x 32) and the 256-k block, odd K, partial panels,
// strides, bias, ReLU, NaN, guard bands and NR-aligned splits; the table
// has the kernel exactly where the CPU can run it; the AMX-BF16 variant
// within its stated bound of the reference, split-independent. Seeds
// printed on failure.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "kernels/dispatch.h"
#include "kernels/gemm/packed_gemm_bf16.h"
#include "kernels/kernel_list.h"
#include "tests/kernels/kernel_test_util.h"

namespace i2a::kernels {
namespace {

using testing::random_vector;

struct Bf16Variant {
  const char* name;
  PackedGemmBf16Fn fn;
  Isa isa;
  int64_t mr, nr;
};

const Bf16Variant kBf16[] = {
#define I2A_ENTRY(family, fn, isa, mr, nr) {#fn, fn, isa, mr, nr},
    I2A_PACKED_GEMM_BF16_KERNELS(I2A_ENTRY)
#undef I2A_ENTRY
};

bool amx_granted() {
#if defined(__x86_64__)
  return cpu_has_amx_bf16() && amx_bf16_permitted();
#else
  return false;
#endif
}

bool runnable(const Bf16Variant& v) { return v.isa == Isa::kScalar || (isa_supported(v.isa) && cpu_has_avx512_bf16()); }

uint32_t bits(float v) {
  uint32_t u = 0;
  std::memcpy(&u, &v, 4);
  return u;
}
float from_bits(uint32_t u) {
  float v = 0;
  std::memcpy(&v, &u, 4);
  return v;
}

TEST(Bf16, ConversionRoundsToNearestEvenAndKeepsSpecialValues) {
  EXPECT_EQ(bf16_from_f32(1.0f), 0x3f80);
  EXPECT_EQ(bf16_from_f32(-2.0f), 0xc000);
  EXPECT_EQ(bf16_from_f32(from_bits(0x3f808000u)), 0x3f80);  // tie, even kept
  EXPECT_EQ(bf16_from_f32(from_bits(0x3f818000u)), 0x3f82);  // tie, rounded up to even
  EXPECT_EQ(bf16_from_f32(from_bits(0x3f808001u)), 0x3f81);  // above the tie
  EXPECT_EQ(bf16_from_f32(from_bits(0x3f807fffu)), 0x3f80);  // below the tie
  EXPECT_EQ(bf16_from_f32(from_bits(0x00000001u)), 0x0000);  // denormal -> +0
  EXPECT_EQ(bf16_from_f32(from_bits(0x807fffffu)), 0x8000);  // denormal -> -0
  EXPECT_EQ(bf16_from_f32(std::numeric_limits<float>::infinity()), 0x7f80);
  EXPECT_EQ(bf16_from_f32(std::numeric_limits<float>::max()), 0x7f80);  // rounds to inf
  const uint16_t nan = bf16_from_f32(from_bits(0x7f800001u));         // signalling NaN -> quiet NaN
  EXPECT_EQ(nan & 0x7fc0, 0x7fc0);
  EXPECT_TRUE(std::isnan(f32_from_bf16(nan)));
  EXPECT_EQ(f32_from_bf16(0x3f80), 1.0f);
}

TEST(Bf16, PackFromColumnsEqualsPackFromRowsAndPadsWithZeros) {
  for (int64_t K : {1, 2, 19, 20}) {
    const int64_t N = 37, nr = 32;
    std::vector<float> w = random_vector(static_cast<size_t>(N * K), 3);  // N x K
    std::vector<float> b(static_cast<size_t>(K * N));                      // W^T
    for (int64_t k = 0; k < K; ++k)
      for (int64_t n = 0; n < N; ++n) b[static_cast<size_t>(k * N + n)] = w[static_cast<size_t>(n * K + k)];
    const size_t elems = static_cast<size_t>(packed_b_bf16_elements(K, N, nr));
    std::vector<uint16_t> p1(elems, 0xffff), p2(elems, 0x1234);
    pack_b_bf16_from_rows(w.data(), K, N, K, nr, p1.data());
    pack_b_bf16_from_cols(b.data(), N, K, N, nr, p2.data());
    EXPECT_EQ(std::memcmp(p1.data(), p2.data(), elems * 2), 0) << "K=" << K;
    const int64_t kp = (K + 1) / 2 * 2;
    // Column 40 of panel 1 does not exist (N = 37): zero; element (k, n) where it exists.
    for (int64_t k = 0; k < kp; ++k)
      for (int64_t j = 0; j < nr; ++j) {
        const int64_t n = 32 + j;
        const uint16_t got = p1[static_cast<size_t>(32 * kp + ((k / 2) * nr + j) * 2 + (k & 1))];
        const uint16_t want = n < N && k < K ? bf16_from_f32(w[static_cast<size_t>(n * K + k)]) : 0;
        ASSERT_EQ(got, want) << "K=" << K << " k=" << k << " n=" << n;
      }
  }
}

constexpr float kGuard = -7.25f;

struct Case {
  int64_t M, N, K, pad;
  bool bias, relu;
  uint32_t seed;
};

std::string describe(const Bf16Variant& v, const Case& c) {
  return std::string(v.name) + " M=" + std::to_string(c.M) + " N=" + std::to_string(c.N) + " K=" +
         std::to_string(c.K) + " pad=" + std::to_string(c.pad) + " bias=" + std::to_string(c.bias) +
         " relu=" + std::to_string(c.relu) + " seed=" + std::to_string(c.seed);
}

struct Operands {
  std::vector<float> a, w, bias;
  std::vector<uint16_t> packed;
  int64_t lda = 0, ldw = 0;
};

Operands make_operands(const Case& c, int64_t nr, bool specials) {
  Operands o;
  o.lda = c.K + c.pad;
  o.ldw = c.K + c.pad;
  o.a = random_vector(static_cast<size_t>(std::max<int64_t>(c.M * o.lda, 1)), c.seed);
  o.w = random_vector(static_cast<size_t>(std::max<int64_t>(c.N * o.ldw, 1)), c.seed + 1, 0.2f);
  o.bias = random_vector(static_cast<size_t>(c.N), c.seed + 2);
  if (specials && c.M > 2 && c.K > 1) {
    o.a[1] = -0.0f;
    o.a[static_cast<size_t>(2 * o.lda)] = std::numeric_limits<float>::quiet_NaN();
  }
  o.packed.assign(static_cast<size_t>(packed_b_bf16_elements(c.K, c.N, nr)) + 32, 0xbeef);
  pack_b_bf16_from_rows(o.w.data(), o.ldw, c.N, c.K, nr, o.packed.data());
  return o;
}

// Runs fn over the ranges into a C with guard rows and columns; returns C
// without the guards after checking them.
std::vector<float> run(PackedGemmBf16Fn fn, const Case& c, const Operands& o, std::initializer_list<GemmRange> ranges) {
  const int64_t ldc = c.N + c.pad + 1, guard_rows = 2;
  std::vector<float> cbuf(static_cast<size_t>((c.M + 2 * guard_rows) * ldc), kGuard);
  PackedGemmBf16Args g;
  g.M = c.M;
  g.N = c.N;
  g.K = c.K;
  g.a = o.a.data();
  g.lda = o.lda;
  g.bp = o.packed.data();
  g.c = cbuf.data() + guard_rows * ldc;
  g.ldc = ldc;
  g.bias_n = c.bias ? o.bias.data() : nullptr;
  g.relu = c.relu;
  for (const GemmRange& r : ranges) fn(g, r);
  std::vector<float> out(static_cast<size_t>(c.M * c.N));
  for (int64_t row = 0; row < c.M + 2 * guard_rows; ++row)
    for (int64_t col = 0; col < ldc; ++col) {
      const float got = cbuf[static_cast<size_t>(row * ldc + col)];
      const int64_t m = row - guard_rows;
      if (m < 0 || m >= c.M || col >= c.N) {
        EXPECT_EQ(std::memcmp(&got, &kGuard, 4), 0) << "guard cell (" << m << ", " << col << ") overwritten";
        continue;
      }
      out[static_cast<size_t>(m * c.N + col)] = got;
    }
  return out;
}

TEST(Bf16, ReferenceIsTheBf16DotProductWithinTheStatedBoundOfFloat32) {
  const Case cases[] = {{5, 40, 120, 0, true, false, 11}, {3, 7, 513, 2, false, false, 12}, {4, 33, 1, 0, true, false, 13}};
  for (const Case& c : cases) {
    SCOPED_TRACE("M=" + std::to_string(c.M) + " N=" + std::to_string(c.N) + " K=" + std::to_string(c.K) +
                 " seed=" + std::to_string(c.seed));
    const Operands o = make_operands(c, 32, false);
    const std::vector<float> got = run(gemm_bf16_dp2_k256_packed_1x32_scalar, c, o, {{0, c.M, 0, c.N}});
    for (int64_t m = 0; m < c.M; ++m)
      for (int64_t n = 0; n < c.N; ++n) {
        double exact_bf16 = c.bias ? static_cast<double>(o.bias[static_cast<size_t>(n)]) : 0.0;
        double exact = exact_bf16, mag = std::fabs(exact);
        for (int64_t k = 0; k < c.K; ++k) {
          const float a = o.a[static_cast<size_t>(m * o.lda + k)], w = o.w[static_cast<size_t>(n * o.ldw + k)];
          exact_bf16 += static_cast<double>(f32_from_bf16(bf16_from_f32(a))) *
                        static_cast<double>(f32_from_bf16(bf16_from_f32(w)));
          exact += static_cast<double>(a) * static_cast<double>(w);
          mag += std::fabs(static_cast<double>(a) * static_cast<double>(w));
        }
        const double g = got[static_cast<size_t>(m * c.N + n)];
        // Float accumulation of exact products: about K ulps of the magnitude.
        ASSERT_NEAR(g, exact_bf16, static_cast<double>(c.K + 2) * 0x1p-24 * mag) << "(" << m << ", " << n << ")";
        // Two bf16 roundings (2^-9 relative each) per product.
        ASSERT_NEAR(g, exact, 2.0 * 0x1p-8 * mag) << "(" << m << ", " << n << ")";
      }
  }
}

TEST(Bf16, EveryVariantMatchesTheReferenceBitForBitAroundEveryTile) {
  uint32_t seed = 500;
  for (const Bf16Variant& v : kBf16) {
    if (!runnable(v)) {
      std::printf("note: %s not run (CPU lacks avx512_bf16)\n", v.name);
      continue;
    }
    const int64_t ms[] = {1, v.mr - 1, v.mr, v.mr + 1, 2 * v.mr + 3};
    const int64_t ns[] = {1, v.nr - 1, v.nr, v.nr + 1, 2 * v.nr + 5, 120};
    const int64_t ks[] = {0, 1, 2, 15, 120, 255, 256, 257, 513};
    for (int64_t M : ms)
      for (int64_t N : ns)
        for (int64_t K : ks) {
          if (M < 1) continue;
          const int mode = static_cast<int>(seed % 4);
          const Case c{M, N, K, mode == 3 ? 5 : 0, mode >= 1, mode >= 2, ++seed};
          SCOPED_TRACE(describe(v, c));
          const Operands o = make_operands(c, v.nr, true);
          const std::vector<float> want = run(gemm_bf16_dp2_k256_packed_1x32_scalar, c, o, {{0, M, 0, N}});
          const std::vector<float> got = run(v.fn, c, o, {{0, M, 0, N}});
          ASSERT_EQ(std::memcmp(want.data(), got.data(), want.size() * 4), 0) << "differs from the reference";
        }
  }
}

TEST(Bf16, PolicyShapesAndSplitsGiveTheReferenceBits) {
  for (const Bf16Variant& v : kBf16) {
    if (!runnable(v)) continue;
    // 411 x 360 x 120 (self-attention q|k|v), split by rows and by panels.
    for (const Case& c : {Case{411, 360, 120, 0, true, false, 7}, Case{411, 120, 480, 0, true, true, 8}}) {
      SCOPED_TRACE(describe(v, c));
      const Operands o = make_operands(c, v.nr, false);
      const std::vector<float> want = run(gemm_bf16_dp2_k256_packed_1x32_scalar, c, o, {{0, c.M, 0, c.N}});
      const int64_t nsplit = (c.N / v.nr / 2) * v.nr;
      const std::vector<float> rows = run(v.fn, c, o, {{0, 200, 0, c.N}, {200, c.M, 0, c.N}});
      const std::vector<float> cols = run(v.fn, c, o, {{0, c.M, 0, nsplit}, {0, c.M, nsplit, c.N}});
      ASSERT_EQ(std::memcmp(want.data(), rows.data(), want.size() * 4), 0) << "row split";
      ASSERT_EQ(std::memcmp(want.data(), cols.data(), want.size() * 4), 0) << "column split";
    }
  }
}

// K = 1, B = 1: C = the bf16 conversion of A itself (+0 for -0), so the vector kernel's
// conversion (VCVTNE2PS2BF16) is checked against bf16_from_f32 on ties,
// denormals, NaN, infinities and overflow.
TEST(Bf16, VectorConversionEqualsTheReferenceOnSpecialValues) {
  const uint32_t specials[] = {0x3f808000u, 0x3f818000u, 0x3f808001u, 0x3f807fffu, 0x00000001u, 0x807fffffu,
                               0x00800000u, 0x7f7fffffu, 0xff7fffffu, 0x7f800000u, 0xff800000u, 0x7fc00000u,
                               0x7f800001u, 0x80000000u, 0x3eaaaaabu, 0xc2f6e979u};
  const int64_t M = static_cast<int64_t>(sizeof(specials) / 4);
  const float one = 1.0f;
  std::vector<uint16_t> packed(static_cast<size_t>(packed_b_bf16_elements(1, 1, 32)));
  pack_b_bf16_from_rows(&one, 1, 1, 1, 32, packed.data());
  for (const Bf16Variant& v : kBf16) {
    if (!runnable(v)) continue;
    std::vector<float> a(static_cast<size_t>(M)), c(static_cast<size_t>(M), kGuard);
    for (int64_t i = 0; i < M; ++i) a[static_cast<size_t>(i)] = from_bits(specials[i]);
    PackedGemmBf16Args g;
    g.M = M;
    g.N = 1;
    g.K = 1;
    g.a = a.data();
    g.lda = 1;
    g.bp = packed.data();
    g.c = c.data();
    g.ldc = 1;
    v.fn(g, {0, M, 0, 1});
    for (int64_t i = 0; i < M; ++i) {
      // c = 0 + (0 + 0 * 0 + bf16(a) * 1): a -0 comes out as +0.
      const float want = 0.0f + f32_from_bf16(bf16_from_f32(a[static_cast<size_t>(i)]));
      const float got = c[static_cast<size_t>(i)];
      if (std::isnan(want)) {
        EXPECT_TRUE(std::isnan(got)) << v.name << " input 0x" << std::hex << specials[i];
      } else {
        EXPECT_EQ(bits(want), bits(got)) << v.name << " input 0x" << std::hex << specials[i] << ": " << got << " vs "
                                         << want;
      }
    }
  }
}

// A vector: the list is empty off x86.
const std::vector<Bf16Variant> kBf16Amx = {
#define I2A_ENTRY(family, fn, isa, mr, nr) {#fn, fn, isa, mr, nr},
    I2A_PACKED_GEMM_BF16_AMX_KERNELS(I2A_ENTRY)
#undef I2A_ENTRY
};

// AMX's TDPBF16PS sums a block's exact bf16 products in an order Intel does
// not specify: the variant must stay within two float sums' error of the
// reference, 2 (pairs + 2) 2^-24 sum |a b| per 256-k block, and give the
// same bits for any split of the output.
void check_amx_case(const Bf16Variant& v, const Case& c) {
  SCOPED_TRACE(describe(v, c));
  const Operands o = make_operands(c, v.nr, false);
  const std::vector<float> want = run(gemm_bf16_dp2_k256_packed_1x32_scalar, c, o, {{0, c.M, 0, c.N}});
  const std::vector<float> got = run(v.fn, c, o, {{0, c.M, 0, c.N}});
  for (int64_t m = 0; m < c.M; ++m)
    for (int64_t n = 0; n < c.N; ++n) {
      double mag = c.bias ? std::fabs(static_cast<double>(o.bias[static_cast<size_t>(n)])) : 0.0;
      for (int64_t k = 0; k < c.K; ++k)
        mag += std::fabs(static_cast<double>(f32_from_bf16(bf16_from_f32(o.a[static_cast<size_t>(m * o.lda + k)]))) *
                         static_cast<double>(f32_from_bf16(bf16_from_f32(o.w[static_cast<size_t>(n * o.ldw + k)]))));
      const double pairs = static_cast<double>(std::min<int64_t>(128, (c.K + 1) / 2));
      const double bound = 2.0 * (pairs + 2.0) * 0x1p-24 * mag + 1e-30;
      const double w = want[static_cast<size_t>(m * c.N + n)], g = got[static_cast<size_t>(m * c.N + n)];
      ASSERT_LE(std::fabs(g - w), bound) << "element (" << m << ", " << n << "): " << g << " vs " << w;
    }
  const int64_t nsplit = (c.N / v.nr / 2) * v.nr, msplit = c.M / 2;
  const std::vector<float> rows = run(v.fn, c, o, {{0, msplit, 0, c.N}, {msplit, c.M, 0, c.N}});
  const std::vector<float> cols = run(v.fn, c, o, {{0, c.M, 0, nsplit}, {0, c.M, nsplit, c.N}});
  ASSERT_EQ(std::memcmp(got.data(), rows.data(), got.size() * 4), 0) << "row split changed bits";
  ASSERT_EQ(std::memcmp(got.data(), cols.data(), got.size() * 4), 0) << "column split changed bits";
}

TEST(Bf16, AmxVariantWithinTheStatedBoundAroundEveryTile) {
  uint32_t seed = 900;
  for (const Bf16Variant& v : kBf16Amx) {
    if (!amx_granted()) {
      std::printf("note: %s not run (no AMX-BF16, or the OS did not grant the tile state)\n", v.name);
      continue;
    }
    const int64_t ms[] = {1, 15, 16, 17, 31, 32, 33, 70};
    const int64_t ns[] = {1, 16, 31, 32, 33, 120};
    const int64_t ks[] = {0, 1, 2, 31, 32, 33, 120, 255, 256, 257, 513};
    for (int64_t M : ms)
      for (int64_t N : ns)
        for (int64_t K : ks) {
          const int mode = static_cast<int>(seed % 4);
          check_amx_case(v, Case{M, N, K, mode == 3 ? 5 : 0, mode >= 1, mode >= 2, ++seed});
          if (HasFatalFailure()) return;
        }
    check_amx_case(v, Case{411, 360, 120, 0, true, false, 7});
    check_amx_case(v, Case{411, 120, 480, 0, true, true, 8});
  }
}

TEST(Bf16, TableHasTheKernelExactlyWhereTheCpuRunsIt) {
  for (Isa isa : {Isa::kScalar, Isa::kAvx2, Isa::kAvx512, Isa::kNeon}) {
    if (!isa_supported(isa)) continue;
    ASSERT_TRUE(init_kernels_for(isa).is_ok());
    const KernelTable& t = kernel_table();
    const bool expected = isa == Isa::kAvx512 && cpu_has_avx512_bf16();
    EXPECT_EQ(t.gemm_packed_bf16.fn != nullptr, expected) << isa_name(isa);
    if (!expected) {
      EXPECT_EQ(t.gemm_packed_bf16_amx.fn, nullptr) << isa_name(isa);
    }
    if (expected) {
      EXPECT_EQ(t.gemm_packed_bf16.nr, t.gemm_packed.nr);
#if defined(__x86_64__)
      EXPECT_EQ(t.gemm_packed_bf16.fn, gemm_bf16_dp2_k256_packed_12x32_avx512bf16);
      EXPECT_EQ(t.gemm_packed_bf16_amx.fn != nullptr, cpu_has_amx_bf16());
#endif
    }
  }
#if !defined(__x86_64__)
  EXPECT_FALSE(cpu_has_avx512_bf16());
#endif
  std::printf("note: avx512_bf16 %s, AMX-BF16 %s on this CPU\n", cpu_has_avx512_bf16() ? "present" : "absent",
              !cpu_has_amx_bf16() ? "absent" : amx_granted() ? "present and granted" : "present, not granted by the OS");
  ASSERT_TRUE(init_kernels_for(best_isa()).is_ok());
}

}  // namespace
}  // namespace i2a::kernels
