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

}  // namespace i2a::runtime
