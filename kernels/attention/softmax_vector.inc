// Body of the vector softmax variants (contract in softmax.h), included by
// softmax_<isa>.cpp inside an anonymous namespace with W = the ISA's float
// lanes, so GCC's generic vectors become that ISA's registers. Every value
// is computed by the scalar kernel's operations, hence the same bits:
//  - max: a lane-wise maximum; for finite inputs the maximum of a set does not
//    depend on the order (±0 ties differ only in sign, and x - (±0) = x for
//    x != 0, 0 - (±0) = ±0 with exp(±0) = 1: the same row);
//  - e_j = exp_nonpositive(x_j - max) lane by lane (exp_nonpositive.h's
//    operations, separate multiply and add as the file is built with
//    -ffp-contract=off);
//  - the sum: four double lanes (j % 4) accumulated in j order, combined as
//    ((l0 + l1) + l2) + l3; rows are summed eight at a time so that their
//    dependent add chains overlap;
//  - y_j = e_j * float(1 / sum).
#include <cstring>

namespace {

// Concrete vector types per width (GCC drops vector_size on dependent types).
template <int W>
struct Vec;
template <>
struct Vec<4> {
  typedef float F __attribute__((vector_size(16)));
  typedef int32_t I __attribute__((vector_size(16)));
};
template <>
struct Vec<8> {
  typedef float F __attribute__((vector_size(32)));
  typedef int32_t I __attribute__((vector_size(32)));
};
template <>
struct Vec<16> {
  typedef float F __attribute__((vector_size(64)));
  typedef int32_t I __attribute__((vector_size(64)));
};
using v4d = double __attribute__((vector_size(32)));
using v4f = float __attribute__((vector_size(16)));

template <int W>
inline typename Vec<W>::F load(const float* p) {
  typename Vec<W>::F v;
  std::memcpy(&v, p, sizeof(v));
  return v;
}

template <int W>
inline void store(float* p, typename Vec<W>::F v) {
  std::memcpy(p, &v, sizeof(v));
}

template <int W>
inline typename Vec<W>::F exp_nonpositive_v(typename Vec<W>::F x) {
  using F = typename Vec<W>::F;
  using I = typename Vec<W>::I;
  const F lo = F{} - 87.0f;
  const I below = x < lo;
  const F clamped = below ? lo : x;
  const F t = clamped * 1.44269504088896341f + 12582912.0f;
  const F n = t - 12582912.0f;
  const F r = (clamped - n * 0.693359375f) - n * -2.12194440e-4f;
  F p = F{} + 1.9875691500e-4f;
  p = p * r + 1.3981999507e-3f;
  p = p * r + 8.3334519073e-3f;
  p = p * r + 4.1665795894e-2f;
  p = p * r + 1.6666665459e-1f;
  p = p * r + 5.0000001201e-1f;
  const F er = p * (r * r) + r + 1.0f;
  const I e = __builtin_convertvector(n, I) + 127;
  const I bits = e << 23;
  F scale;
  std::memcpy(&scale, &bits, sizeof(scale));
  const F y = er * scale;
  return below ? F{} : y;
}

// The row's maximum: lane-wise, then across the lanes and the tail.
template <int W>
inline float row_max(const float* row, int64_t n) {
  using F = typename Vec<W>::F;
  float mx = row[0];
  int64_t j = 0;
  if (n >= W) {
    F m = load<W>(row);
    for (j = W; j + W <= n; j += W) {
      const F v = load<W>(row + j);
      m = v > m ? v : m;
    }
    float lanes[W];
    std::memcpy(lanes, &m, sizeof(lanes));
    for (int l = 0; l < W; ++l) mx = lanes[l] > mx ? lanes[l] : mx;
  }
  for (; j < n; ++j) mx = row[j] > mx ? row[j] : mx;
  return mx;
}

// max, then e_j in place (row of n).
template <int W>
inline void exp_row(float* row, int64_t n) {
  const float mx = row_max<W>(row, n);
  int64_t k = 0;
  for (; k + W <= n; k += W) store<W>(row + k, exp_nonpositive_v<W>(load<W>(row + k) - mx));
  if (k < n) {  // the tail in one padded vector: lanes are independent, so the same bits
    float tail[W] = {};
    const size_t bytes = static_cast<size_t>(n - k) * sizeof(float);
    std::memcpy(tail, row + k, bytes);
    store<W>(tail, exp_nonpositive_v<W>(load<W>(tail) - mx));
    std::memcpy(row + k, tail, bytes);
  }
}

inline double row_sum_tail(const float* row, int64_t j, int64_t n, v4d lanes) {
  double lane[4];
  std::memcpy(lane, &lanes, sizeof(lane));
  for (int l = 0; j < n; ++j, ++l) lane[l] += static_cast<double>(row[j]);
  return ((lane[0] + lane[1]) + lane[2]) + lane[3];
}

inline v4d widen(const float* p) {
  v4f v;
  std::memcpy(&v, p, sizeof(v));
  return __builtin_convertvector(v, v4d);
}

template <int W>
inline void scale_row(float* row, int64_t n, double sum) {
  const float inv = static_cast<float>(1.0 / sum);
  int64_t k = 0;
  for (; k + W <= n; k += W) store<W>(row + k, load<W>(row + k) * inv);
  for (; k < n; ++k) row[k] *= inv;
}

template <int W>
void softmax_rows_vector(float* x, int64_t n, int64_t ld, int64_t row_begin, int64_t row_end) {
  constexpr int kRows = 8;
  const int64_t n4 = n / 4 * 4;
  int64_t r = row_begin;
  for (; r + kRows <= row_end; r += kRows) {
    for (int i = 0; i < kRows; ++i) exp_row<W>(x + (r + i) * ld, n);
    v4d acc[kRows] = {};
    for (int64_t j = 0; j < n4; j += 4)
      for (int i = 0; i < kRows; ++i) acc[i] += widen(x + (r + i) * ld + j);
    for (int i = 0; i < kRows; ++i) {
      float* row = x + (r + i) * ld;
      scale_row<W>(row, n, row_sum_tail(row, n4, n, acc[i]));
    }
  }
  for (; r < row_end; ++r) {
    float* row = x + r * ld;
    exp_row<W>(row, n);
    v4d acc = {};
    for (int64_t j = 0; j < n4; j += 4) acc += widen(row + j);
    scale_row<W>(row, n, row_sum_tail(row, n4, n, acc));
  }
}

}  // namespace
