#include "motion/joint_path.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace i2a::motion {
namespace {

using robot::JointVector;
using robot::all_finite;
using robot::kArmDof;

double distance(const JointVector& a, const JointVector& b) {
  double sum = 0.0;
  for (int j = 0; j < kArmDof; ++j) sum += (a[j] - b[j]) * (a[j] - b[j]);
  return std::sqrt(sum);
}

// Coefficients of p(u0 + w t) in powers of t, for p of degree n (<= 5).
template <size_t N>
std::array<double, N> shifted(const std::array<double, N>& a, double u0, double w) {
  std::array<double, N> c = a;
  // Taylor shift by u0 (repeated synthetic division), then scale by w^k.
  for (size_t i = 0; i + 1 < N; ++i) {
    for (size_t k = N - 1; k > i; --k) c[k - 1] += u0 * c[k];
  }
  double scale = 1.0;
  for (size_t k = 0; k < N; ++k) {
    c[k] *= scale;
    scale *= w;
  }
  return c;
}

// Bernstein coefficients on [0, 1] of the power-basis polynomial a: the
// polynomial lies within their convex hull.
template <size_t N>
std::array<double, N> bernstein(const std::array<double, N>& a) {
  constexpr int n = static_cast<int>(N) - 1;
  std::array<double, N> b{};
  for (int i = 0; i <= n; ++i) {
    double sum = 0.0;
    double binom_ik = 1.0;  // C(i, k)
    double binom_nk = 1.0;  // C(n, k)
    for (int k = 0; k <= i; ++k) {
      sum += binom_ik / binom_nk * a[k];
      binom_ik = binom_ik * (i - k) / (k + 1);
      binom_nk = binom_nk * (n - k) / (k + 1);
    }
    b[i] = sum;
  }
  return b;
}

template <size_t N>
std::array<double, N - 1> derivative(const std::array<double, N>& a) {
  std::array<double, N - 1> d{};
  for (size_t k = 1; k < N; ++k) d[k - 1] = static_cast<double>(k) * a[k];
  return d;
}

template <size_t N>
double horner(const std::array<double, N>& a, double u) {
  double r = 0.0;
  for (size_t k = N; k-- > 0;) r = r * u + a[k];
  return r;
}

template <size_t N>
double abs_bound(const std::array<double, N>& a, double u0, double u1) {
  double m = 0.0;
  for (double b : bernstein(shifted(a, u0, u1 - u0))) m = std::max(m, std::abs(b));
  return m;
}

}  // namespace

Status JointPath::build(const PathStart& start, std::span<const JointVector> waypoints) {
  segment_count_ = 0;
  knot_s_[0] = 0.0;
  if (waypoints.empty()) return Status::error("joint path: no waypoint (expected 1 to 64)");
  if (waypoints.size() > static_cast<size_t>(kMaxWaypoints)) {
    return Status::error("joint path: " + std::to_string(waypoints.size()) + " waypoints, expected at most " +
                         std::to_string(kMaxWaypoints));
  }
  if (!all_finite(start.q) || !all_finite(start.dq_ds) || !all_finite(start.d2q_ds2)) {
    return Status::error("joint path: the start state has a non-finite value");
  }
  const int n = static_cast<int>(waypoints.size());
  std::array<JointVector, kKnots> d1{}, d2{};
  knot_q_[0] = start.q;
  d1[0] = start.dq_ds;
  d2[0] = start.d2q_ds2;
  for (int i = 0; i < n; ++i) {
    if (!all_finite(waypoints[i])) {
      return Status::error("joint path: waypoint " + std::to_string(i) + " has a non-finite value");
    }
    const double h = distance(waypoints[i], knot_q_[i]);
    if (!(h >= kMinKnotDistance)) {
      return Status::error("joint path: waypoint " + std::to_string(i) + " repeats the " +
                           (i == 0 ? std::string("start") : "previous waypoint") + " (distance " +
                           std::to_string(h) + " rad, expected at least 1e-9)");
    }
    knot_q_[i + 1] = waypoints[i];
    knot_s_[i + 1] = knot_s_[i] + h;
  }
  // Interior knots: derivatives of the parabola through the neighbours.
  for (int i = 1; i < n; ++i) {
    const double h0 = knot_s_[i] - knot_s_[i - 1];
    const double h1 = knot_s_[i + 1] - knot_s_[i];
    for (int j = 0; j < kArmDof; ++j) {
      const double delta0 = (knot_q_[i][j] - knot_q_[i - 1][j]) / h0;
      const double delta1 = (knot_q_[i + 1][j] - knot_q_[i][j]) / h1;
      d1[i][j] = (h1 * delta0 + h0 * delta1) / (h0 + h1);
      d2[i][j] = 2.0 * (delta1 - delta0) / (h0 + h1);
    }
  }
  {
    const double h = knot_s_[n] - knot_s_[n - 1];
    for (int j = 0; j < kArmDof; ++j) d1[n][j] = (knot_q_[n][j] - knot_q_[n - 1][j]) / h;
    d2[n] = JointVector{};
  }
  for (int i = 0; i < n; ++i) {
    const double h = knot_s_[i + 1] - knot_s_[i];
    for (int j = 0; j < kArmDof; ++j) {
      const double p0 = knot_q_[i][j], p1 = knot_q_[i + 1][j];
      const double v0 = d1[i][j] * h, v1 = d1[i + 1][j] * h;
      const double a0 = d2[i][j] * h * h, a1 = d2[i + 1][j] * h * h;
      const double dp = p1 - p0;
      coefficients_[i][j] = {p0,
                             v0,
                             0.5 * a0,
                             10.0 * dp - 6.0 * v0 - 4.0 * v1 - 1.5 * a0 + 0.5 * a1,
                             -15.0 * dp + 8.0 * v0 + 7.0 * v1 + 1.5 * a0 - a1,
                             6.0 * dp - 3.0 * v0 - 3.0 * v1 - 0.5 * a0 + 0.5 * a1};
    }
  }
  start_ = start;
  segment_count_ = n;
  return Status::ok();
}

int JointPath::segment_at(double s) const noexcept {
  if (segment_count_ == 0) return -1;
  // First knot strictly above s, minus one; s at or beyond the end maps to
  // the last segment (u = 1 there).
  const auto* begin = knot_s_.data() + 1;
  const auto* end = knot_s_.data() + segment_count_;
  return static_cast<int>(std::upper_bound(begin, end, s) - begin);
}

namespace {
template <int Order>
JointVector evaluate(const auto& coefficients, double s0, double h, double s) {
  const double u = std::clamp((s - s0) / h, 0.0, 1.0);
  JointVector out{};
  for (int j = 0; j < kArmDof; ++j) {
    const auto& c = coefficients[j];
    if constexpr (Order == 0) {
      out[j] = horner(c, u);
    } else if constexpr (Order == 1) {
      out[j] = horner(derivative(c), u) / h;
    } else if constexpr (Order == 2) {
      out[j] = horner(derivative(derivative(c)), u) / (h * h);
    } else {
      out[j] = horner(derivative(derivative(derivative(c))), u) / (h * h * h);
    }
  }
  return out;
}
}  // namespace

#define I2A_JOINT_PATH_EVAL(ORDER)                                          \
  const int i = segment_at(s);                                              \
  if (i < 0) return JointVector{};                                          \
  const double h = knot_s_[i + 1] - knot_s_[i];                             \
  return evaluate<ORDER>(coefficients_[i], knot_s_[i], h, s)

JointVector JointPath::position(double s) const noexcept {
  if (segment_count_ == 0) return start_.q;
  I2A_JOINT_PATH_EVAL(0);
}
JointVector JointPath::first_derivative(double s) const noexcept { I2A_JOINT_PATH_EVAL(1); }
JointVector JointPath::second_derivative(double s) const noexcept { I2A_JOINT_PATH_EVAL(2); }
JointVector JointPath::third_derivative(double s) const noexcept { I2A_JOINT_PATH_EVAL(3); }
#undef I2A_JOINT_PATH_EVAL

template <int Order>
JointVector JointPath::bound(double s0, double s1) const noexcept {
  JointVector out{};
  if (segment_count_ == 0) return out;
  s0 = std::clamp(s0, 0.0, length());
  s1 = std::clamp(s1, 0.0, length());
  if (s1 < s0) std::swap(s0, s1);
  for (int i = segment_at(s0), last = segment_at(s1); i <= last; ++i) {
    const double h = knot_s_[i + 1] - knot_s_[i];
    const double u0 = std::clamp((s0 - knot_s_[i]) / h, 0.0, 1.0);
    const double u1 = std::clamp((s1 - knot_s_[i]) / h, 0.0, 1.0);
    for (int j = 0; j < kArmDof; ++j) {
      const auto& c = coefficients_[i][j];
      double b;
      if constexpr (Order == 1) {
        b = abs_bound(derivative(c), u0, u1) / h;
      } else if constexpr (Order == 2) {
        b = abs_bound(derivative(derivative(c)), u0, u1) / (h * h);
      } else {
        b = abs_bound(derivative(derivative(derivative(c))), u0, u1) / (h * h * h);
      }
      out[j] = std::max(out[j], b);
    }
  }
  return out;
}

JointVector JointPath::derivative_bound(double s0, double s1) const noexcept { return bound<1>(s0, s1); }
JointVector JointPath::second_derivative_bound(double s0, double s1) const noexcept { return bound<2>(s0, s1); }
JointVector JointPath::third_derivative_bound(double s0, double s1) const noexcept { return bound<3>(s0, s1); }

void JointPath::position_range(double s0, double s1, JointVector* lower, JointVector* upper) const noexcept {
  *lower = position(s0);
  *upper = *lower;
  if (segment_count_ == 0) return;
  s0 = std::clamp(s0, 0.0, length());
  s1 = std::clamp(s1, 0.0, length());
  if (s1 < s0) std::swap(s0, s1);
  for (int i = segment_at(s0), last = segment_at(s1); i <= last; ++i) {
    const double h = knot_s_[i + 1] - knot_s_[i];
    const double u0 = std::clamp((s0 - knot_s_[i]) / h, 0.0, 1.0);
    const double u1 = std::clamp((s1 - knot_s_[i]) / h, 0.0, 1.0);
    for (int j = 0; j < kArmDof; ++j) {
      for (double b : bernstein(shifted(coefficients_[i][j], u0, u1 - u0))) {
        (*lower)[j] = std::min((*lower)[j], b);
        (*upper)[j] = std::max((*upper)[j], b);
      }
    }
  }
}

}  // namespace i2a::motion
