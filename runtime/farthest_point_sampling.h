// Farthest point sampling over feature vectors, dgl's CPU farthest_point_sampler
// semantics (policy doc §7.4), one batch item:
//   features: n x dim float32 rows (cast to float64 element by element);
//   squared Euclidean distances summed over dims in order, in double;
//   start at index 0; iteration i sets (i == 0) or lowers (later) each point's
//   distance to the sampled set, then picks the first index whose distance is
//   strictly greater than a running maximum starting at -1 (ties -> lowest
//   index, NaN never picked, all distances 0 -> index 0).
// dist_scratch holds n doubles; indices receives `count` indices.
#pragma once

#include <cstdint>

namespace i2a::runtime {

void farthest_point_sample(const float* features, int64_t n, int64_t dim, int64_t count,
                           double* dist_scratch, int64_t* indices);

// The same picks, and for each pick i >= 1 its relative margin
// (best - runner_up) / best over the distances it was chosen from (0 for a
// tie, 1 when no other candidate is positive): how close the decision was.
// A pick whose margin is below the features' relative error can go either way.
void farthest_point_sample_margins(const float* features, int64_t n, int64_t dim, int64_t count,
                                   double* dist_scratch, int64_t* indices, double* margins);

}  // namespace i2a::runtime
