// bench_kernels: every GEMM variant of kernels/kernel_list.h on the policy's
// shapes, against a naive triple loop measured in the same run (ratio =
// naive time / variant time). Median, p99 and worst of the repetitions.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "kernels/gemm/gemm.h"
#include "kernels/kernel_list.h"

namespace {

using namespace i2a::kernels;

void naive(const GemmArgs& g, const GemmRange&) {
  for (int64_t m = 0; m < g.M; ++m)
    for (int64_t n = 0; n < g.N; ++n) {
      float acc = 0;
      for (int64_t k = 0; k < g.K; ++k) acc += g.a[m * g.lda + k] * g.b[k * g.ldb + n];
      g.c[m * g.ldc + n] = acc + (g.bias_n ? g.bias_n[n] : 0.0f);
    }
}

struct Stats {
  double median, p99, worst;
};

Stats time_it(GemmFn fn, const GemmArgs& g, int reps) {
  std::vector<double> t(static_cast<size_t>(std::max(reps, 1)));
  for (double& slot : t) {
    const auto a = std::chrono::steady_clock::now();
    fn(g, {0, g.M, 0, g.N});
    slot = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - a).count();
  }
  std::sort(t.begin(), t.end());
  const size_t n = t.size();
  return {t[n / 2], t[std::min(n - 1, static_cast<size_t>(0.99 * static_cast<double>(n)))], t[n - 1]};
}

// The -mfma build of a kernel needs a CPU with FMA.
bool runnable(const char* name) {
  if (std::string(name).find("fma3") == std::string::npos) return true;
#if defined(__x86_64__)
  return __builtin_cpu_supports("fma");
#else
  return false;
#endif
}

}  // namespace

int main() {
  struct Shape {
    const char* what;
    int64_t M, N, K;
  };
  const Shape shapes[] = {{"self-attn q/k/v (411 tokens)", 411, 360, 120},
                          {"FFN / out proj (411 tokens)", 411, 120, 120},
                          {"context K/V (2048 tokens)", 2048, 240, 120},
                          {"FPN 3x3 conv (120 ch, 32x32)", 120, 1024, 1080},
                          {"attention scores (411 x 411, hd 15)", 411, 411, 15}};
  std::mt19937 rng(1);
  std::normal_distribution<float> nd;
  for (const Shape& s : shapes) {
    std::vector<float> a(static_cast<size_t>(s.M * s.K)), b(static_cast<size_t>(s.K * s.N)), c(static_cast<size_t>(s.M * s.N)),
        bias(static_cast<size_t>(s.N));
    for (auto* v : {&a, &b, &bias})
      for (float& x : *v) x = nd(rng);
    GemmArgs g;
    g.M = s.M, g.N = s.N, g.K = s.K, g.a = a.data(), g.lda = s.K, g.b = b.data(), g.ldb = s.N, g.c = c.data(), g.ldc = s.N;
    g.bias_n = bias.data();
    const double flop = 2.0 * static_cast<double>(s.M * s.N * s.K);
    const int reps = std::max(5, static_cast<int>(2e9 / flop / 10));
    const Stats base = time_it(naive, g, std::max(3, reps / 4));
    std::printf("%s: M=%lld N=%lld K=%lld\n", s.what, static_cast<long long>(s.M), static_cast<long long>(s.N),
                static_cast<long long>(s.K));
    std::printf("  %-28s median %9.1f us  p99 %9.1f  worst %9.1f  %6.2f GFLOP/s  ratio 1.00\n", "naive loop (baseline)",
                base.median, base.p99, base.worst, flop / base.median * 1e-3);
#define I2A_BENCH(family, fn, isa)                                                                                   \
  if (runnable(#fn)) {                                                                                               \
    const Stats st = time_it(fn, g, reps);                                                                           \
    std::printf("  %-28s median %9.1f us  p99 %9.1f  worst %9.1f  %6.2f GFLOP/s  ratio %.2f\n", #fn, st.median, st.p99, \
                st.worst, flop / st.median * 1e-3, base.median / st.median);                                         \
  }
    I2A_GEMM_KERNELS(I2A_BENCH)
#undef I2A_BENCH
  }
  return 0;
}
