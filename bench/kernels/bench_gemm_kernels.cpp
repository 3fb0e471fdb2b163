// bench_gemm_kernels [--reps N] [--only gemm|conv] [--filter TEXT] [--isa NAME]: every
// packed GEMM variant this CPU runs at the policy's shapes, the backbone's
// convolutions through every implicit-GEMM variant, and the convolutions'
// column-panel packers alone, as GFLOP/s and as a share of the one-core FMA
// peak of the variant's ISA measured in the same run (kernels/peak/
// fma_peak.h), next to the unpacked fma_k256 kernel the engine used before;
// the opt-in bf16 kernels at the same GEMM shapes where the CPU runs them.
// Wall-clock median, p99 and worst of the repetitions, and the median of the
// thread's CPU time, from which GFLOP/s and the share are computed: on a
// shared machine a window of milliseconds is often preempted, which the wall
// clock counts and the CPU time does not. The peak is the fastest of many
// short windows (what the core can reach), printed again at the end.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <random>
#include <string>
#include <vector>

#include "kernels/conv2d/conv_gemm.h"
#include "kernels/dispatch.h"
#include "kernels/gemm/packed_gemm.h"
#include "kernels/gemm/packed_gemm_bf16.h"
#include "kernels/kernel_list.h"
#include "kernels/peak/fma_peak.h"

namespace {

using namespace i2a::kernels;
using Clock = std::chrono::steady_clock;

struct Stats {
  double median, p99, worst;  // wall clock, us
  double cpu_median;          // this thread's CPU time, us (excludes preemption)
};

double thread_cpu_us() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e6 + static_cast<double>(ts.tv_nsec) * 1e-3;
}

template <typename F>
Stats time_us(F&& fn, int reps) {
  std::vector<double> t(static_cast<size_t>(std::max(reps, 1))), cpu(t.size());
  for (size_t i = 0; i < t.size(); ++i) {
    const double c0 = thread_cpu_us();
    const auto a = Clock::now();
    fn();
    t[i] = std::chrono::duration<double, std::micro>(Clock::now() - a).count();
    cpu[i] = thread_cpu_us() - c0;
  }
  std::sort(t.begin(), t.end());
  std::sort(cpu.begin(), cpu.end());
  const size_t n = t.size();
  return {t[n / 2], t[std::min(n - 1, static_cast<size_t>(0.99 * static_cast<double>(n)))], t[n - 1], cpu[n / 2]};
}

// The peak is what the core can reach: the fastest of many short windows
// (a window of a few ms on a shared core is often cut by the scheduler, and
// the median of such windows read 40 % of the real peak here).
double peak_gflops(Isa isa) {
  const int64_t iters = 200'000;
  volatile float sink = 0;
  const Stats s = time_us([&] { sink = sink + fma_peak_loop(isa, iters, 1.0f); }, 41);
  double best = s.cpu_median;
  for (int rep = 0; rep < 41; ++rep) {
    const double c0 = thread_cpu_us();
    sink = sink + fma_peak_loop(isa, iters, 1.0f);
    best = std::min(best, thread_cpu_us() - c0);
  }
  return static_cast<double>(iters * fma_peak_flops_per_iteration(isa)) / best * 1e-3;
}

struct Shape {
  const char* what;
  int64_t M, N, K;
};

struct ConvShape {
  const char* what;
  int64_t cin, size, k, stride, pad, cout;
};

}  // namespace

int main(int argc, char** argv) {
  int reps = 30;
  std::string only;    // "gemm", "conv" or all
  std::string filter;  // run only the shapes whose name contains this
  std::string only_isa;
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::strcmp(argv[i], "--reps") == 0) reps = std::max(3, std::atoi(argv[i + 1]));
    if (std::strcmp(argv[i], "--only") == 0) only = argv[i + 1];
    if (std::strcmp(argv[i], "--filter") == 0) filter = argv[i + 1];
    if (std::strcmp(argv[i], "--isa") == 0) only_isa = argv[i + 1];
  }
  // --isa NAME: only that ISA's variants (the peak of every ISA is still measured).
  const auto wanted = [&](Isa isa) { return isa_supported(isa) && (only_isa.empty() || only_isa == isa_name(isa)); };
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
  std::printf("one-core FMA peak (14-16 chains, unrolled):");
  for (Isa isa : isas)
    if (isa_supported(isa)) std::printf("  %s %.1f GFLOP/s", isa_name(isa), peak[static_cast<int>(isa)]);
  std::printf("\n");

  std::mt19937 rng(1);
  std::normal_distribution<float> nd;
  for (const Shape& s : shapes) {
    if (only == "conv") break;
    if (!filter.empty() && std::strstr(s.what, filter.c_str()) == nullptr) continue;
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
      std::printf("  %-42s median %9.1f us  p99 %9.1f  worst %9.1f  cpu %9.1f us  %7.1f GFLOP/s\n", name,
                  st.median, st.p99, st.worst, st.cpu_median, flop / st.cpu_median * 1e-3);
    }
#define I2A_BENCH(family, fn, isa, mr, nr)                                                                       \
  if (wanted(isa)) {                                                                                      \
    std::vector<float> packed(static_cast<size_t>(packed_b_floats(s.K, s.N, nr)));                               \
    pack_b_from_rows(w.data(), s.K, s.N, s.K, nr, packed.data());                                                \
    PackedGemmArgs g;                                                                                            \
    g.M = s.M, g.N = s.N, g.K = s.K, g.a = a.data(), g.lda = s.K, g.bp = packed.data(), g.c = c.data();         \
    g.ldc = s.N, g.bias_n = bias.data();                                                                         \
    const Stats st = time_us([&] { fn(g, {0, g.M, 0, g.N}); }, isa == Isa::kScalar ? 3 : r);                    \
    const double gf = flop / st.cpu_median * 1e-3;                                                               \
    std::printf("  %-42s median %9.1f us  p99 %9.1f  worst %9.1f  cpu %9.1f us  %7.1f GFLOP/s  %5.1f %% of %s peak\n", \
                #fn, st.median, st.p99, st.worst, st.cpu_median, gf, 100.0 * gf / peak[static_cast<int>(isa)],   \
                isa_name(isa));                                                                                  \
  }
    I2A_PACKED_GEMM_KERNELS(I2A_BENCH)
#undef I2A_BENCH
    // The opt-in bf16 kernels (packed_gemm_bf16.h): the share is of the
    // float32 FMA peak, so above 100 % is possible (two multiply-adds per
    // lane and instruction); the ratio to the fp32 kernel is the point.
#define I2A_BENCH_BF16(fn, nr, runs, isa)                                                                        \
  if (runs) {                                   \
    std::vector<uint16_t> packed(static_cast<size_t>(packed_b_bf16_elements(s.K, s.N, nr)));                     \
    pack_b_bf16_from_rows(w.data(), s.K, s.N, s.K, nr, packed.data());                                           \
    PackedGemmBf16Args g;                                                                                        \
    g.M = s.M, g.N = s.N, g.K = s.K, g.a = a.data(), g.lda = s.K, g.bp = packed.data(), g.c = c.data();         \
    g.ldc = s.N, g.bias_n = bias.data();                                                                         \
    const Stats st = time_us([&] { fn(g, {0, g.M, 0, g.N}); }, isa == Isa::kScalar ? 3 : r);                    \
    const double gf = flop / st.cpu_median * 1e-3;                                                               \
    std::printf("  %-42s median %9.1f us  p99 %9.1f  worst %9.1f  cpu %9.1f us  %7.1f GFLOP/s  %5.1f %% of %s fp32 peak\n", \
                #fn, st.median, st.p99, st.worst, st.cpu_median, gf, 100.0 * gf / peak[static_cast<int>(isa)],   \
                isa_name(isa));                                                                                  \
  }
#define I2A_BENCH(family, fn, isa, mr, nr) \
  I2A_BENCH_BF16(fn, nr, only_isa.empty() && (isa == Isa::kScalar || (isa_supported(isa) && cpu_has_avx512_bf16())), isa)
    I2A_PACKED_GEMM_BF16_KERNELS(I2A_BENCH)
#undef I2A_BENCH
#define I2A_BENCH(family, fn, isa, mr, nr) I2A_BENCH_BF16(fn, nr, only_isa.empty() && cpu_has_amx_bf16() && amx_bf16_permitted(), isa)
    I2A_PACKED_GEMM_BF16_AMX_KERNELS(I2A_BENCH)
#undef I2A_BENCH
#undef I2A_BENCH_BF16
  }

  // The backbone's convolutions (paper config: CLIP ModifiedResNet-50 at
  // 256 x 256, FPN at 32 x 32) through the implicit-GEMM kernels, one
  // thread, the column panels packed inside the timed call as in the engine.
  const ConvShape convs[] = {{"stem1 3x3/2 3->32, 256^2 in", 3, 256, 3, 2, 1, 32},
                             {"stem2 3x3 32->32 at 128^2", 32, 128, 3, 1, 1, 32},
                             {"stem3 3x3 32->64 at 128^2", 32, 128, 3, 1, 1, 64},
                             {"layer1 1x1 256->64 at 64^2", 256, 64, 1, 1, 0, 64},
                             {"layer1 3x3 64->64 at 64^2", 64, 64, 3, 1, 1, 64},
                             {"layer1 1x1 64->256 at 64^2", 64, 64, 1, 1, 0, 256},
                             {"layer2 3x3 128->128 at 64^2", 128, 64, 3, 1, 1, 128},
                             {"layer2 3x3 128->128 at 32^2", 128, 32, 3, 1, 1, 128},
                             {"layer2 1x1 128->512 at 32^2", 128, 32, 1, 1, 0, 512},
                             {"layer3 3x3 256->256 at 16^2", 256, 16, 3, 1, 1, 256},
                             {"layer3 1x1 1024->256 at 16^2", 1024, 16, 1, 1, 0, 256},
                             {"layer4 3x3 512->512 at 8^2", 512, 8, 3, 1, 1, 512},
                             {"FPN 3x3 120->120 at 32^2", 120, 32, 3, 1, 1, 120}};
  for (const ConvShape& cs : convs) {
    if (only == "gemm") break;
    if (!filter.empty() && std::strstr(cs.what, filter.c_str()) == nullptr) continue;
    const ConvGeometry geo{cs.cin, cs.size, cs.size, cs.k, cs.stride, cs.pad};
    const int64_t K = cs.cin * cs.k * cs.k, P = geo.out_height() * geo.out_width();
    std::vector<float> x(static_cast<size_t>(cs.cin * cs.size * cs.size)), w(static_cast<size_t>(cs.cout * K)),
        y(static_cast<size_t>(cs.cout * P)), bias(static_cast<size_t>(cs.cout));
    for (auto* v : {&x, &w, &bias})
      for (float& f : *v) f = nd(rng);
    const double flop = 2.0 * static_cast<double>(cs.cout * P * K);
    const int r = std::max(reps, static_cast<int>(std::min(500.0, 3e9 / flop)));
    std::printf("%s: Cout=%lld P=%lld K=%lld (%.1f MFLOP)\n", cs.what, static_cast<long long>(cs.cout),
                static_cast<long long>(P), static_cast<long long>(K), flop * 1e-6);
#define I2A_BENCH(family, fn, isa, mr, nr)                                                                      \
  if (wanted(isa) && isa != Isa::kScalar) {                                                              \
    std::vector<float> scratch(static_cast<size_t>(conv_panel_floats(nr)));                       \
    ConvGemmArgs g;                                                                                             \
    g.w = w.data(), g.bias = bias.data(), g.cout = cs.cout, g.geo = geo, g.x = x.data(), g.y = y.data();        \
    g.relu = true;                                                                                              \
    const Stats st = time_us([&] { fn(g, {0, cs.cout, 0, P}, scratch.data()); }, r);                            \
    const double gf = flop / st.cpu_median * 1e-3;                                                              \
    std::printf("  %-46s median %9.1f us  p99 %9.1f  worst %9.1f  cpu %9.1f us  %7.1f GFLOP/s  %5.1f %% of %s peak\n", \
                #fn, st.median, st.p99, st.worst, st.cpu_median, gf, 100.0 * gf / peak[static_cast<int>(isa)],  \
                isa_name(isa));                                                                                 \
  }
    I2A_CONV_GEMM_KERNELS(I2A_BENCH)
#undef I2A_BENCH
    // The packers alone: every panel and 256-k block of the convolution, as
    // the conv kernels above pack them (NR 32), in the same run.
    std::vector<float> panel(static_cast<size_t>(conv_panel_floats(32)));
#define I2A_BENCH(family, fn, isa)                                                                              \
  if (wanted(isa)) {                                                                                     \
    ConvGemmArgs g;                                                                                             \
    g.geo = geo, g.x = x.data();                                                                                \
    const Stats st = time_us(                                                                                   \
        [&] {                                                                                                   \
          for (int64_t p0 = 0; p0 < P; p0 += 32)                                                                \
            for (int64_t k0 = 0; k0 < K; k0 += kConvKBlock)                                                     \
              fn(g, k0, std::min(kConvKBlock, K - k0), p0, std::min<int64_t>(32, P - p0), 32, panel.data());   \
        },                                                                                                      \
        r);                                                                                                     \
    std::printf("  %-46s median %9.1f us  p99 %9.1f  worst %9.1f  cpu %9.1f us  (packing only, NR 32)\n", #fn, \
                st.median, st.p99, st.worst, st.cpu_median);                                                    \
  }
    I2A_CONV_PACK_KERNELS(I2A_BENCH)
#undef I2A_BENCH
  }
  std::printf("one-core FMA peak again at the end:");
  for (Isa isa : isas)
    if (isa_supported(isa) && isa != Isa::kScalar) std::printf("  %s %.1f GFLOP/s", isa_name(isa), peak_gflops(isa));
  std::printf("\n");
  return 0;
}
