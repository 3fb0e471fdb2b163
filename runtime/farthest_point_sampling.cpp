#include "runtime/farthest_point_sampling.h"

#include <algorithm>

namespace i2a::runtime {

void farthest_point_sample(const float* features, int64_t n, int64_t dim, int64_t count,
                           double* dist, int64_t* indices) {
  int64_t sample = 0;
  indices[0] = 0;
  for (int64_t i = 0; i + 1 < count; ++i) {
    int64_t argmax = 0;
    double best = -1.0;
    const float* s = features + sample * dim;
    for (int64_t j = 0; j < n; ++j) {
      const float* p = features + j * dim;
      double d = 0.0;
      for (int64_t c = 0; c < dim; ++c) {
        const double diff = static_cast<double>(p[c]) - static_cast<double>(s[c]);
        d += diff * diff;
      }
      if (i == 0 || dist[j] > d) dist[j] = d;
      if (dist[j] > best) {
        argmax = j;
        best = dist[j];
      }
    }
    sample = argmax;
    indices[i + 1] = sample;
  }
}

void farthest_point_sample_margins(const float* features, int64_t n, int64_t dim, int64_t count,
                                   double* dist, int64_t* indices, double* margins) {
  int64_t sample = 0;
  indices[0] = 0;
  if (count > 0) margins[0] = 1.0;
  for (int64_t i = 0; i + 1 < count; ++i) {
    int64_t argmax = 0;
    double best = -1.0, second = -1.0;
    const float* s = features + sample * dim;
    for (int64_t j = 0; j < n; ++j) {
      const float* p = features + j * dim;
      double d = 0.0;
      for (int64_t c = 0; c < dim; ++c) {
        const double diff = static_cast<double>(p[c]) - static_cast<double>(s[c]);
        d += diff * diff;
      }
      if (i == 0 || dist[j] > d) dist[j] = d;
      if (dist[j] > best) {
        second = best;
        argmax = j;
        best = dist[j];
      } else if (dist[j] > second) {
        second = dist[j];
      }
    }
    sample = argmax;
    indices[i + 1] = sample;
    margins[i + 1] = best > 0.0 ? (best - std::max(second, 0.0)) / best : 0.0;
  }
}

}  // namespace i2a::runtime
