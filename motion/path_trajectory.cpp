#include "motion/path_trajectory.h"

#include <algorithm>
#include <array>
#include <span>
#include <cmath>
#include <limits>
#include <string>

#include "motion/joint_limits.h"

namespace i2a::motion {
namespace {

using robot::JointVector;
using robot::kArmDof;

constexpr double kInfinity = std::numeric_limits<double>::infinity();

double ratio(double numerator, double denominator) {
  return denominator > 1e-12 ? numerator / denominator : kInfinity;
}

// The path's derivative bounds and the scaled joint limits over [s0, s1].
struct RegionBounds {
  JointVector d1, d2, d3, velocity, acceleration, jerk;
};

RegionBounds region_bounds(const JointPath& path, const robot::ArmModel& model, double s0, double s1, double scale) {
  RegionBounds b;
  b.d1 = path.derivative_bound(s0, s1);
  b.d2 = path.second_derivative_bound(s0, s1);
  b.d3 = path.third_derivative_bound(s0, s1);
  JointVector q_lower, q_upper;
  path.position_range(s0, s1, &q_lower, &q_upper);
  b.velocity = velocity_limit_over(model, q_lower, q_upper);
  const DerivativeLimits& limits = derivative_limits(model);
  for (int j = 0; j < kArmDof; ++j) {
    b.velocity[j] *= scale;
    b.acceleration[j] = scale * limits.acceleration[j];
    b.jerk[j] = scale * limits.jerk[j];
  }
  return b;
}

enum class Excess { kNone, kVelocity, kAcceleration, kJerk };

// Which limit the motion with |ds/dt| <= vs, |d2s/dt2| <= a, |d3s/dt3| <= jerk
// may exceed over the region (first failing joint in *joint).
Excess excess(const RegionBounds& b, double vs, double a, double jerk, int* joint) {
  constexpr double kTolerance = 1.0 + 1e-9;
  for (int j = 0; j < kArmDof; ++j) {
    *joint = j;
    if (b.d1[j] * vs > b.velocity[j] * kTolerance) return Excess::kVelocity;
    if (b.d2[j] * vs * vs + b.d1[j] * a > b.acceleration[j] * kTolerance) return Excess::kAcceleration;
    if (b.d3[j] * vs * vs * vs + 3.0 * b.d2[j] * vs * a + b.d1[j] * jerk > b.jerk[j] * kTolerance) return Excess::kJerk;
  }
  return Excess::kNone;
}

}  // namespace

Status PathTrajectory::plan(const JointPath& path, const robot::ArmModel& model, double v0, double a0,
                            double limit_scale, int max_windows) {
  const Status windowed = plan_windows(path, model, v0, a0, limit_scale, max_windows);
  if (windowed.is_ok() || max_windows == 1) return windowed;
  const Status single = plan_windows(path, model, v0, a0, limit_scale, 1);
  return single.is_ok() ? single : windowed;
}

Status PathTrajectory::plan_windows(const JointPath& path, const robot::ArmModel& model, double v0, double a0,
                                    double limit_scale, int max_windows) {
  path_ = path;
  profile_ = JerkLimitedProfile();
  if (path.waypoint_count() == 0) return Status::error("trajectory: the path is empty");
  if (!(limit_scale > 0.0 && limit_scale <= 1.0)) {
    return Status::error("trajectory: limit scale " + std::to_string(limit_scale) + " outside (0, 1]");
  }
  if (max_windows < 1 || max_windows > JerkLimitedProfile::kMaxWindows) {
    return Status::error("trajectory: " + std::to_string(max_windows) + " speed windows, expected 1 to " +
                         std::to_string(JerkLimitedProfile::kMaxWindows));
  }
  if (!std::isfinite(v0) || !std::isfinite(a0) || v0 < 0.0) {
    return Status::error("trajectory: start speed " + std::to_string(v0) + " / acceleration " +
                         std::to_string(a0) + " must be finite, the speed >= 0");
  }
  const double length = path.length();
  // Windows along s, aligned to the knots (a sharp turn sits at a knot):
  // each segment cut into equal pieces, or a few segments per window.
  const int segments = path.waypoint_count();
  std::array<double, JerkLimitedProfile::kMaxWindows + 1> edge{};
  int count = 0;
  if (segments <= max_windows) {
    const int pieces = max_windows / segments;
    for (int k = 0; k < segments; ++k) {
      const double s0 = k == 0 ? 0.0 : path.waypoint_s(k - 1), s1 = path.waypoint_s(k);
      for (int p = 0; p < pieces; ++p) edge[static_cast<size_t>(++count)] = s0 + (s1 - s0) * (p + 1) / pieces;
    }
  } else {
    const int per = (segments + max_windows - 1) / max_windows;
    for (int k = per - 1; k < segments; k += per) edge[static_cast<size_t>(++count)] = path.waypoint_s(k);
    if (edge[static_cast<size_t>(count)] < length) edge[static_cast<size_t>(++count)] = length;
  }
  edge[static_cast<size_t>(count)] = length;
  // V, A, J for the whole path, as if it started at rest (the single
  // plan): velocity up to the whole limit, half the acceleration and a
  // third of the jerk per term. A and J stay those for the whole path; each
  // window then gets the highest V at which its own bounds keep every limit
  // with that A and J (at least the whole path's V: its bounds are smaller).
  const RegionBounds all = region_bounds(path, model, 0.0, length, limit_scale);
  double v_max = kInfinity;
  for (int j = 0; j < kArmDof; ++j) {
    if (all.d1[j] > 1e-12 && !(all.velocity[j] > 0.0)) {
      return Status::error("trajectory: joint " + std::to_string(j + 1) +
                           " must move where its velocity limit is zero (too close to its position limit)");
    }
    v_max = std::min({v_max, ratio(all.velocity[j], all.d1[j]), std::sqrt(ratio(0.5 * all.acceleration[j], all.d2[j])),
                      std::cbrt(ratio(all.jerk[j] / 3.0, all.d3[j]))});
  }
  if (!std::isfinite(v_max) || !(v_max > 0.0)) {
    return Status::error("trajectory: no positive path speed fits the limits (path length " +
                         std::to_string(length) + ")");
  }
  double a_max = kInfinity;
  for (int j = 0; j < kArmDof; ++j) {
    a_max = std::min({a_max, ratio(all.acceleration[j] - all.d2[j] * v_max * v_max, all.d1[j]),
                      ratio(all.jerk[j] / 3.0, 3.0 * all.d2[j] * v_max)});
  }
  double j_max = kInfinity;
  for (int j = 0; j < kArmDof; ++j) {
    j_max = std::min(j_max, ratio(all.jerk[j] - all.d3[j] * v_max * v_max * v_max - 3.0 * all.d2[j] * v_max * a_max,
                                  all.d1[j]));
  }
  j_max = std::min(j_max, 1e12);
  if (!(a_max > 0.0) || !(j_max > 0.0)) {
    return Status::error("trajectory: no positive path acceleration and jerk fit the limits");
  }
  std::array<SpeedWindow, JerkLimitedProfile::kMaxWindows> windows{};
  for (int w = 0; w < count; ++w) {
    const RegionBounds b =
        region_bounds(path, model, edge[static_cast<size_t>(w)], edge[static_cast<size_t>(w + 1)], limit_scale);
    int joint = 0;
    double hi = kInfinity;
    for (int j = 0; j < kArmDof; ++j) hi = std::min(hi, ratio(b.velocity[j], b.d1[j]));
    hi = std::min(hi, 1e3 * v_max);
    double lo = v_max;  // holds: the window's bounds are within the whole path's
    if (hi > lo && excess(b, lo, a_max, j_max, &joint) == Excess::kNone) {
      if (excess(b, hi, a_max, j_max, &joint) == Excess::kNone) {
        lo = hi;
      } else {
        for (int i = 0; i < 60 && hi - lo > 1e-12 * hi; ++i) {
          const double mid = 0.5 * (lo + hi);
          (excess(b, mid, a_max, j_max, &joint) == Excess::kNone ? lo : hi) = mid;
        }
      }
    } else {
      lo = v_max;
    }
    windows[static_cast<size_t>(w)] = SpeedWindow{edge[static_cast<size_t>(w + 1)], lo};
  }
  const std::span<const SpeedWindow> window_span(windows.data(), static_cast<size_t>(count));
  // From a moving start the profile first settles from (v0, a0) to its
  // first plateau; over that stretch it is checked with its own speed and
  // acceleration (the rest of the path with each window's V and A, J as
  // chosen). A softer jerk makes the stretch longer but gentler, so does a
  // softer acceleration; a limit the start state itself breaks is an error
  // (the loop keeps the running chunk). The running motion was planned
  // with limit_scale; the stretch that leaves it may use half of the
  // remaining margin (the joint limits hold for any scale <= 1), so a
  // motion at its planned speed can go on.
  const double settle_scale = limit_scale + 0.5 * (1.0 - limit_scale);
  for (int attempt = 0; attempt < 60; ++attempt) {
    I2A_RETURN_IF_ERROR(profile_.plan(length, v0, a0, a_max, j_max, window_span));
    const double peak = a0 > 0.0 ? v0 + 0.5 * a0 * a0 / j_max : v0;
    const double vs = std::max(peak, profile_.settle_speed()), as = std::max(a_max, std::abs(a0));
    // Window by window (a bound over a longer stretch is looser than the
    // largest of its parts' bounds).
    int joint = 0;
    Excess found = Excess::kNone;
    const double settle_end = profile_.settle_s();
    for (int w = 0; w < count && found == Excess::kNone && edge[static_cast<size_t>(w)] < settle_end; ++w) {
      const double s1 = std::min(edge[static_cast<size_t>(w + 1)], settle_end);
      found = excess(region_bounds(path, model, edge[static_cast<size_t>(w)], s1, settle_scale), vs, as, j_max, &joint);
    }
    if (found == Excess::kNone) return Status::ok();
    if (found == Excess::kAcceleration && a_max > 1e-3) {
      a_max *= 0.7;  // a gentler slow-down puts less acceleration on the curve
      continue;
    }
    if (found != Excess::kJerk) {
      profile_ = JerkLimitedProfile();
      return Status::error(std::string("trajectory: joint ") + std::to_string(joint + 1) + " would exceed its " +
                           (found == Excess::kVelocity ? "velocity" : "acceleration") +
                           " limit at the start speed " + std::to_string(v0) +
                           " (the path turns too sharply for the motion it starts from)");
    }
    j_max *= 0.7;
  }
  profile_ = JerkLimitedProfile();
  return Status::error("trajectory: no path jerk fits the limits from start speed " + std::to_string(v0));
}

TrajectorySample PathTrajectory::at(double t) const noexcept {
  const ProfileSample p = profile_.at(t);
  TrajectorySample out;
  out.s = p.s;
  out.q = path_.position(p.s);
  const JointVector d1 = path_.first_derivative(p.s);
  const JointVector d2 = path_.second_derivative(p.s);
  for (int j = 0; j < kArmDof; ++j) {
    out.dq[j] = d1[j] * p.v;
    out.ddq[j] = d2[j] * p.v * p.v + d1[j] * p.a;
  }
  out.finished = t >= profile_.end_time();
  return out;
}

}  // namespace i2a::motion
