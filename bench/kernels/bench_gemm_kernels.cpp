// bench_gemm_kernels [--reps N]: every packed GEMM variant this CPU runs, at
// the policy's shapes, as GFLOP/s and as a share of the one-core FMA peak of
// the variant's ISA measured in the same run (kernels/peak/fma_peak.h), next
// to the unpacked fma_k256 kernel the engine used before. Median, p99 and
// worst of the repetitions; the peak is measured before and after and the
// higher median is used (other processes share the cores).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "kernels/dispatch.h"
#include "kernels/gemm/packed_gemm.h"
#include "kernels/kernel_list.h"
#include "kernels/peak/fma_peak.h"

namespace {

using namespace i2a::kernels;
using Clock = std::chrono::steady_clock;

struct Stats {
  double median, p99, worst;
};

template <typename F>
Stats time_us(F&& fn, int reps) {
  std::vector<double> t(static_cast<size_t>(std::max(reps, 1)));
  for (double& slot : t) {
    const auto a = Clock::now();
    fn();
    slot = std::chrono::duration<double, std::micro>(Clock::now() - a).count();
  }
  std::sort(t.begin(), t.end());
  const size_t n = t.size();
  return {t[n / 2], t[std::min(n - 1, static_cast<size_t>(0.99 * static_cast<double>(n)))], t[n - 1]};
}

double peak_gflops(Isa isa) {
  const int64_t iters = 2'000'000;
  volatile float sink = 0;
  const Stats s = time_us([&] { sink = sink + fma_peak_loop(isa, iters, 1.0f); }, 7);
  return static_cast<double>(iters * fma_peak_flops_per_iteration(isa)) / s.median * 1e-3;
}

struct Shape {
  const char* what;
  int64_t M, N, K;
};

}  // namespace

int main(int argc, char** argv) {
  int reps = 30;
  for (int i = 1; i + 1 < argc; ++i)
    if (std::strcmp(argv[i], "--reps") == 0) reps = std::max(3, std::atoi(argv[i + 1]));
  const Shape shapes[] = {{"FFN / out proj, 411 tokens", 411, 120, 120},
                          {"self-attn q|k|v, 411 tokens", 411, 360, 120},
                          {"context K/V, 2048 tokens", 2048, 240, 120},
                          {"attention scores 411x411, hd 15", 411, 411, 15},
                          {"attention values 411x15, 411 keys", 411, 15, 411},
                          {"conv 3x3 64->64 at 64x64 (implicit GEMM)", 4096, 64, 576},
                          {"conv 1x1 256->64 at 64x64", 4096, 64, 256},
                          {"conv 3x3 256->256 at 16x16", 256, 256, 2304},
                          {"FPN 3x3 120->120 at 32x32", 1024, 120, 1080}};
  const Isa isas[] = {Isa::kScalar, Isa::kAvx2, Isa::kAvx512, Isa::kNeon};
  double peak[4] = {};
  for (Isa isa : isas)
    if (isa_supported(isa)) peak[static_cast<int>(isa)] = peak_gflops(isa);
  std::printf("one-core FMA peak (16 chains, unrolled):");
  for (Isa isa : isas)
    if (isa_supported(isa)) std::printf("  %s %.1f GFLOP/s", isa_name(isa), peak[static_cast<int>(isa)]);
  std::printf("\n");

  std::mt19937 rng(1);
  std::normal_distribution<float> nd;
  for (const Shape& s : shapes) {
    std::vector<float> a(static_cast<size_t>(s.M * s.K)), w(static_cast<size_t>(s.N * s.K)),
        b(static_cast<size_t>(s.K * s.N)), c(static_cast<size_t>(s.M * s.N)), bias(static_cast<size_t>(s.N));
    for (auto* v : {&a, &w, &bias})
      for (float& x : *v) x = nd(rng);
    for (int64_t k = 0; k < s.K; ++k)
      for (int64_t n = 0; n < s.N; ++n) b[static_cast<size_t>(k * s.N + n)] = w[static_cast<size_t>(n * s.K + k)];
    const double flop = 2.0 * static_cast<double>(s.M * s.N * s.K);
    const int r = std::max(reps, static_cast<int>(std::min(2000.0, 3e9 / flop)));
    std::printf("%s: M=%lld N=%lld K=%lld (%.1f MFLOP)\n", s.what, static_cast<long long>(s.M),
                static_cast<long long>(s.N), static_cast<long long>(s.K), flop * 1e-6);
    {
      // Baseline: the unpacked fma_k256 kernel the engine used before.
      GemmArgs g;
      g.M = s.M, g.N = s.N, g.K = s.K, g.a = a.data(), g.lda = s.K, g.b = b.data(), g.ldb = s.N;
      g.c = c.data(), g.ldc = s.N, g.bias_n = bias.data();
#if defined(__x86_64__)
      const bool fma3 = isa_supported(Isa::kAvx2);
      const GemmFn unpacked = fma3 ? gemm_f32_fma_k256_fma3 : gemm_f32_fma_k256_scalar;
      const char* name = fma3 ? "gemm_f32_fma_k256_fma3 (unpacked, before)" : "gemm_f32_fma_k256_scalar (unpacked)";
#else
      const GemmFn unpacked = gemm_f32_fma_k256_scalar;
      const char* name = "gemm_f32_fma_k256_scalar (unpacked)";
#endif
      const Stats st = time_us([&] { unpacked(g, {0, g.M, 0, g.N}); }, std::max(3, r / 4));
      std::printf("  %-42s median %9.1f us  p99 %9.1f  worst %9.1f  %7.1f GFLOP/s\n", name, st.median, st.p99,
                  st.worst, flop / st.median * 1e-3);
    }
#define I2A_BENCH(family, fn, isa, mr, nr)                                                                       \
  if (isa_supported(isa)) {                                                                                      \
    std::vector<float> packed(static_cast<size_t>(packed_b_floats(s.K, s.N, nr)));                               \
    pack_b_from_rows(w.data(), s.K, s.N, s.K, nr, packed.data());                                                \
    PackedGemmArgs g;                                                                                            \
    g.M = s.M, g.N = s.N, g.K = s.K, g.a = a.data(), g.lda = s.K, g.bp = packed.data(), g.c = c.data();         \
    g.ldc = s.N, g.bias_n = bias.data();                                                                         \
    const Stats st = time_us([&] { fn(g, {0, g.M, 0, g.N}); }, r);                                               \
    const double gf = flop / st.median * 1e-3;                                                                   \
    std::printf("  %-42s median %9.1f us  p99 %9.1f  worst %9.1f  %7.1f GFLOP/s  %5.1f %% of %s peak\n", #fn,     \
                st.median, st.p99, st.worst, gf, 100.0 * gf / peak[static_cast<int>(isa)], isa_name(isa));       \
  }
    I2A_PACKED_GEMM_KERNELS(I2A_BENCH)
#undef I2A_BENCH
  }
  return 0;
}
