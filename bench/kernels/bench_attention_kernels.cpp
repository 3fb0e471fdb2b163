// bench_attention_kernels [--reps N]: one attention head of the policy's
// shapes (self-attention over 411 tokens, cross-attention of one trajectory
// row and of 16 rows over the 2048 context tokens; head dim 15) through
// every fused-attention variant this CPU runs, next to the path it replaced
// with the same ISA's kernels (pack the head's keys and values, packed GEMM
// q k^T, softmax_exp, packed GEMM P v, 1/sum on the outputs: the same bits).
// Median of the thread's CPU time per head (on a shared machine the wall
// clock counts preemption), GFLOP/s of the useful 4·t·s·hd FLOPs (q k^T and
// P v) and the share of the ISA's one-core FMA peak measured in this run,
// and the fused / unfused time ratio.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <random>
#include <string>
#include <vector>

#include "kernels/attention/fused_attention.h"
#include "kernels/dispatch.h"
#include "kernels/kernel_list.h"
#include "kernels/peak/fma_peak.h"

namespace {

using namespace i2a::kernels;

double thread_cpu_us() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e6 + static_cast<double>(ts.tv_nsec) * 1e-3;
}

template <typename F>
double median_cpu_us(F&& fn, int reps) {
  std::vector<double> cpu(static_cast<size_t>(std::max(reps, 1)));
  for (double& c : cpu) {
    const double c0 = thread_cpu_us();
    fn();
    c = thread_cpu_us() - c0;
  }
  std::sort(cpu.begin(), cpu.end());
  return cpu[cpu.size() / 2];
}

// The fastest of many short windows: what the core can reach.
double peak_gflops(Isa isa) {
  const int64_t iters = 200'000;
  volatile float sink = 0;
  double best = 1e30;
  for (int rep = 0; rep < 41; ++rep) {
    const double c0 = thread_cpu_us();
    sink = sink + fma_peak_loop(isa, iters, 1.0f);
    best = std::min(best, thread_cpu_us() - c0);
  }
  return static_cast<double>(iters * fma_peak_flops_per_iteration(isa)) / best * 1e-3;
}

struct Variant {
  const char* name;
  FusedAttentionFn fn;
  Isa isa;
};

const Variant kVariants[] = {
#define I2A_ENTRY(family, fn, isa, rows) {#fn, fn, isa},
    I2A_FUSED_ATTENTION_KERNELS(I2A_ENTRY)
#undef I2A_ENTRY
};

struct Shape {
  const char* what;
  int64_t t, s;
};

}  // namespace

int main(int argc, char** argv) {
  int reps = 30;
  for (int i = 1; i + 1 < argc; ++i)
    if (std::strcmp(argv[i], "--reps") == 0) reps = std::max(3, std::atoi(argv[i + 1]));
  const int64_t hd = 15, f = 120;  // one head of the paper config's 8
  const Shape shapes[] = {{"self-attention, 411 tokens", 411, 411},
                          {"cross-attention, 1 row x 2048 context tokens", 1, 2048},
                          {"cross-attention, 16 rows x 2048 context tokens", 16, 2048}};
  std::mt19937 rng(1);
  std::normal_distribution<float> nd;
  for (const Variant& var : kVariants) {
    if (!isa_supported(var.isa)) continue;
    if (!init_kernels_for(var.isa).is_ok()) return 1;
    const KernelTable& kt = kernel_table();
    const double peak = peak_gflops(var.isa);
    std::printf("%s (one-core %s FMA peak %.1f GFLOP/s)\n", var.name, isa_name(var.isa), peak);
    for (const Shape& sh : shapes) {
      // Rows as in the engine: q (t x F), [k | v] (s x 2F), the head's columns a slice.
      std::vector<float> q(static_cast<size_t>(sh.t * f)), kv(static_cast<size_t>(sh.s * 2 * f));
      for (float& x : q) x = nd(rng) * 0.3f;
      for (float& x : kv) x = nd(rng);
      std::vector<float> out(static_cast<size_t>(sh.t * f)), out_ref(out.size());
      std::vector<float> scratch(static_cast<size_t>(fused_attention_scratch_floats(sh.s)));
      std::vector<float> kp(static_cast<size_t>(packed_b_floats(hd, sh.s, kt.gemm_packed.nr)));
      std::vector<float> vp(static_cast<size_t>(packed_b_floats(sh.s, hd, kt.gemm_packed_narrow.nr)));
      std::vector<float> scores(static_cast<size_t>(sh.t * sh.s + sh.t));
      FusedAttentionArgs a;
      a.rows = sh.t;
      a.keys = sh.s;
      a.head_dim = hd;
      a.q = q.data();
      a.ldq = f;
      a.k = kv.data();
      a.ldk = 2 * f;
      a.v = kv.data() + f;
      a.ldv = 2 * f;
      a.out = out.data();
      a.ldo = f;
      auto fused = [&] { var.fn(a, 0, sh.t, scratch.data()); };
      auto unfused = [&] {
        pack_b_from_rows(a.k, a.ldk, sh.s, hd, kt.gemm_packed.nr, kp.data());
        pack_b_from_cols(a.v, a.ldv, sh.s, hd, kt.gemm_packed_narrow.nr, vp.data());
        PackedGemmArgs g;
        g.M = sh.t;
        g.N = sh.s;
        g.K = hd;
        g.a = a.q;
        g.lda = f;
        g.bp = kp.data();
        g.c = scores.data();
        g.ldc = sh.s;
        kt.gemm_packed.fn(g, {0, sh.t, 0, sh.s});
        float* inv = scores.data() + sh.t * sh.s;
        kt.softmax_exp_rows(scores.data(), sh.s, sh.s, 0, sh.t, inv);
        PackedGemmArgs p;
        p.M = sh.t;
        p.N = hd;
        p.K = sh.s;
        p.a = scores.data();
        p.lda = sh.s;
        p.bp = vp.data();
        p.c = out_ref.data();
        p.ldc = f;
        kt.gemm_packed_narrow.fn(p, {0, sh.t, 0, hd});
        for (int64_t r = 0; r < sh.t; ++r)
          for (int64_t i = 0; i < hd; ++i) out_ref[static_cast<size_t>(r * f + i)] *= inv[r];
      };
      const double flop = 4.0 * static_cast<double>(sh.t * sh.s * hd);
      const int r = std::max(reps, static_cast<int>(std::min(3000.0, 2e8 / flop)));
      // Alternate the two, several rounds, to share the machine's state.
      std::vector<double> tf, tu;
      for (int round = 0; round < 5; ++round) {
        tf.push_back(median_cpu_us(fused, r));
        tu.push_back(median_cpu_us(unfused, r));
      }
      std::sort(tf.begin(), tf.end());
      std::sort(tu.begin(), tu.end());
      const double f_us = tf[tf.size() / 2], u_us = tu[tu.size() / 2];
      const bool same = std::memcmp(out.data(), out_ref.data(), out.size() * sizeof(float)) == 0;
      std::printf("  %-48s fused %8.1f us %6.1f GFLOP/s %5.1f %% | unfused %8.1f us %6.1f GFLOP/s %5.1f %% | "
                  "fused/unfused %.3f | outputs %s\n",
                  sh.what, f_us, flop / f_us * 1e-3, 100.0 * flop / f_us * 1e-3 / peak, u_us, flop / u_us * 1e-3,
                  100.0 * flop / u_us * 1e-3 / peak, f_us / u_us, same ? "bit-identical" : "DIFFER");
    }
  }
  return 0;
}
