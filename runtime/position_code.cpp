#include "runtime/position_code.h"

#include <cmath>

namespace i2a::runtime {
namespace {

float exp_f(float x) { return static_cast<float>(std::exp(static_cast<double>(x))); }
float sin_f(float x) { return static_cast<float>(std::sin(static_cast<double>(x))); }
float cos_f(float x) { return static_cast<float>(std::cos(static_cast<double>(x))); }

constexpr double kLog10000 = 9.210340371976184;  // math.log(10000.0)

}  // namespace

void rotary3d(const float* xyz, int64_t xyz_stride, int64_t n, int64_t feature_dim, float* cos_out,
              float* sin_out) {
  const int64_t d = feature_dim / 3;
  const float scale = static_cast<float>(-kLog10000 / static_cast<double>(d));
  float freq[1024];
  const int64_t nf = d / 2;
  for (int64_t k = 0; k < nf && k < 1024; ++k) freq[k] = exp_f(static_cast<float>(2 * k) * scale);
  for (int64_t p = 0; p < n; ++p) {
    float* c = cos_out + p * feature_dim;
    float* s = sin_out + p * feature_dim;
    for (int64_t axis = 0; axis < 3; ++axis) {
      const float v = xyz[p * xyz_stride + axis];
      for (int64_t k = 0; k < nf; ++k) {
        const float arg = v * freq[k];
        const float cv = cos_f(arg), sv = sin_f(arg);
        const int64_t o = axis * d + 2 * k;
        c[o] = cv;
        c[o + 1] = cv;
        s[o] = sv;
        s[o + 1] = sv;
      }
    }
  }
}

void sinusoidal_embedding(float s, int64_t feature_dim, float* out) {
  const int64_t half = feature_dim / 2;
  const float scale = static_cast<float>(-(kLog10000 / static_cast<double>(half - 1)));
  for (int64_t k = 0; k < half; ++k) {
    const float w = exp_f(static_cast<float>(k) * scale);
    const float arg = s * w;
    out[k] = sin_f(arg);
    out[half + k] = cos_f(arg);
  }
}

}  // namespace i2a::runtime
