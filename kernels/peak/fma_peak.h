// The FMA peak of one core for an ISA: a loop of 14-16 independent fused
// multiply-add chains, fully unrolled (a loop that is not unrolled, or with
// fewer chains than latency x ports, reads a fraction of the real peak).
// Benchmarks time it on the machine at hand and report every stage as a
// share of it. Each call performs iterations x fma_peak_flops_per_iteration
// floating-point operations (2 per lane per FMA) and returns a value derived
// from all accumulators so that nothing is optimised away.
#pragma once

#include <cstdint>

#include "kernels/dispatch.h"

namespace i2a::kernels {

float fma_peak_loop_scalar(int64_t iterations, float seed);
float fma_peak_loop_avx2(int64_t iterations, float seed);
float fma_peak_loop_avx512(int64_t iterations, float seed);
float fma_peak_loop_neon(int64_t iterations, float seed);

// Floating-point operations per iteration of the ISA's loop (chains x
// lanes x 2); 0 if the ISA has no loop in this build.
int64_t fma_peak_flops_per_iteration(Isa isa);
// Runs the ISA's loop (which must be supported); returns its checksum.
float fma_peak_loop(Isa isa, int64_t iterations, float seed);

}  // namespace i2a::kernels
