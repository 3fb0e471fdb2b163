#include "motion/jerk_limited_profile.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace i2a::motion {
namespace {

ProfileSample advance(const ProfileSample& x, double jerk, double dt) {
  ProfileSample y;
  y.s = x.s + dt * (x.v + dt * (0.5 * x.a + dt * jerk / 6.0));
  y.v = x.v + dt * (x.a + 0.5 * dt * jerk);
  y.a = x.a + dt * jerk;
  y.j = jerk;
  return y;
}

}  // namespace

double speed_change_duration(double from, double to, double acceleration, double jerk) noexcept {
  const double dv = std::abs(to - from);
  if (dv >= acceleration * acceleration / jerk) return dv / acceleration + acceleration / jerk;
  return 2.0 * std::sqrt(dv / jerk);
}

double speed_change_distance(double from, double to, double acceleration, double jerk) noexcept {
  // Symmetric acceleration pulse: the mean speed is the mean of the ends.
  return 0.5 * (from + to) * speed_change_duration(from, to, acceleration, jerk);
}

void JerkLimitedProfile::add_phase(double duration, double jerk) noexcept {
  if (!(duration > 0.0) || phase_count_ >= kMaxPhases) return;
  const double begin = phase_count_ > 0 ? phase_end_[phase_count_ - 1] : 0.0;
  phase_end_[phase_count_] = begin + duration;
  jerk_[phase_count_] = jerk;
  ++phase_count_;
}

void JerkLimitedProfile::add_speed_change(double from, double to) noexcept {
  const double a_max = limits_.acceleration, j_max = limits_.jerk;
  const double dv = std::abs(to - from), sign = to >= from ? 1.0 : -1.0;
  if (dv >= a_max * a_max / j_max) {
    add_phase(a_max / j_max, sign * j_max);
    add_phase(dv / a_max - a_max / j_max, 0.0);
    add_phase(a_max / j_max, -sign * j_max);
  } else {
    const double t = std::sqrt(dv / j_max);
    add_phase(t, sign * j_max);
    add_phase(t, -sign * j_max);
  }
}

void JerkLimitedProfile::add_stop(double v, double a) noexcept {
  const double a_max = limits_.acceleration, j_max = limits_.jerk;
  if (a > 0.0) {
    add_phase(a / j_max, -j_max);
    v += 0.5 * a * a / j_max;
    a = 0.0;
  }
  if (v <= 0.5 * a * a / j_max) {
    // Already braking as hard as the jerk allows: release the brake.
    add_phase(-a / j_max, j_max);
    return;
  }
  // Deepen the deceleration to a_min, hold it, release it so that the
  // speed reaches zero as the acceleration does.
  double a_min = -std::sqrt(0.5 * a * a + j_max * v);
  double hold = 0.0;
  if (a_min < -a_max) {
    a_min = -a_max;
    hold = (v + 0.5 * a * a / j_max - a_max * a_max / j_max) / a_max;
  }
  add_phase((a - a_min) / j_max, -j_max);
  add_phase(hold, 0.0);
  add_phase(-a_min / j_max, j_max);
}

void JerkLimitedProfile::integrate() noexcept {
  ProfileSample x = start_;
  double begin = 0.0;
  for (int i = 0; i < phase_count_; ++i) {
    phase_start_[i] = x;
    phase_start_[i].j = jerk_[i];
    x = advance(x, jerk_[i], phase_end_[i] - begin);
    begin = phase_end_[i];
  }
  end_ = ProfileSample{x.s, 0.0, 0.0, 0.0};  // unclamped: plan() and stopping_from() check it
}

Status JerkLimitedProfile::plan(double length, double v0, double a0, const ProfileLimits& limits) {
  phase_count_ = 0;
  settle_phase_ = 0;
  start_time_ = 0.0;
  length_ = 0.0;
  if (!std::isfinite(length) || !std::isfinite(v0) || !std::isfinite(a0) || length < 0.0 || v0 < 0.0) {
    return Status::error("time parameterisation: expected a finite length >= 0 and start speed >= 0, got length " +
                         std::to_string(length) + ", speed " + std::to_string(v0) + ", acceleration " +
                         std::to_string(a0));
  }
  if (!(limits.velocity > 0.0 && limits.acceleration > 0.0 && limits.jerk > 0.0) ||
      !std::isfinite(limits.velocity) || !std::isfinite(limits.acceleration) || !std::isfinite(limits.jerk)) {
    return Status::error("time parameterisation: limits must be finite and positive, got V " +
                         std::to_string(limits.velocity) + ", A " + std::to_string(limits.acceleration) + ", J " +
                         std::to_string(limits.jerk));
  }
  limits_ = limits;
  length_ = length;
  start_ = ProfileSample{0.0, v0, a0, 0.0};
  const double j_max = limits.jerk;
  // Bring the acceleration to zero first.
  double v1 = v0, d0 = 0.0;
  if (a0 != 0.0) {
    const double t = std::abs(a0) / j_max, jerk = a0 > 0.0 ? -j_max : j_max;
    v1 = v0 + a0 * t + 0.5 * jerk * t * t;
    d0 = v0 * t + 0.5 * a0 * t * t + jerk * t * t * t / 6.0;
    if (v1 < -1e-9) {
      phase_count_ = 0;
      return Status::error("time parameterisation: start speed " + std::to_string(v0) + " with acceleration " +
                           std::to_string(a0) + " cannot come to zero acceleration without reversing");
    }
    v1 = std::max(v1, 0.0);
    add_phase(t, jerk);
  }
  const double remaining = length - d0;
  const double a_max = limits.acceleration;
  auto distance_with_peak = [&](double vp) {
    return speed_change_distance(v1, vp, a_max, j_max) + speed_change_distance(vp, 0.0, a_max, j_max);
  };
  double vp;
  if (v1 <= limits.velocity) {
    if (speed_change_distance(v1, 0.0, a_max, j_max) > remaining + 1e-12) {
      phase_count_ = 0;
      return Status::error("time parameterisation: the path (" + std::to_string(length) +
                           ") is too short to stop from start speed " + std::to_string(v0));
    }
    if (distance_with_peak(limits.velocity) <= remaining) {
      vp = limits.velocity;
    } else {
      double lo = v1, hi = limits.velocity;
      for (int i = 0; i < 100 && hi - lo > 1e-15 * hi; ++i) {
        const double mid = 0.5 * (lo + hi);
        (distance_with_peak(mid) <= remaining ? lo : hi) = mid;
      }
      vp = lo;
    }
  } else {
    vp = limits.velocity;
    if (distance_with_peak(vp) > remaining + 1e-12) {
      // Too short to settle at V and stop: settle lower. Slowing straight
      // to rest (vp = 0) is the shortest; between it and V the distance is
      // continuous in vp, so bisection finds a vp that fits exactly.
      if (speed_change_distance(v1, 0.0, a_max, j_max) > remaining + 1e-12) {
        phase_count_ = 0;
        return Status::error("time parameterisation: the path (" + std::to_string(length) +
                             ") is too short to slow from " + std::to_string(v1) + " to the path's speed limit " +
                             std::to_string(limits.velocity) + " and stop");
      }
      double lo = 0.0, hi = limits.velocity;  // distance(lo) <= remaining < distance(hi)
      for (int i = 0; i < 100 && hi - lo > 1e-15 * hi; ++i) {
        const double mid = 0.5 * (lo + hi);
        (distance_with_peak(mid) <= remaining ? lo : hi) = mid;
      }
      vp = lo;
    }
  }
  add_speed_change(v1, vp);
  settle_phase_ = phase_count_;
  if (vp > 1e-12) add_phase(std::max(0.0, remaining - distance_with_peak(vp)) / vp, 0.0);
  add_speed_change(vp, 0.0);
  integrate();
  // The phases end at the length up to rounding; the plan ends exactly
  // there (anything more than rounding would be a jump: refuse it).
  if (std::abs(end_.s - length_) > 1e-9 * (1.0 + length_)) {
    const double reached = end_.s;
    phase_count_ = 0;
    return Status::error("time parameterisation: the phases end at s = " + std::to_string(reached) +
                         ", not at the length " + std::to_string(length_));
  }
  end_.s = length_;
  return Status::ok();
}

double JerkLimitedProfile::settle_s() const noexcept {
  return settle_phase_ < phase_count_ ? phase_start_[settle_phase_].s : end_.s;
}

JerkLimitedProfile JerkLimitedProfile::stopping_from(double t) const noexcept {
  JerkLimitedProfile stop;
  stop.limits_ = limits_;
  stop.length_ = length_;
  stop.start_time_ = t;
  stop.start_ = at(t);
  stop.start_.j = 0.0;
  stop.settle_phase_ = 0;
  stop.add_stop(stop.start_.v, stop.start_.a);
  stop.integrate();
  if (stop.end_.s >= length_) return *this;
  return stop;
}

ProfileSample JerkLimitedProfile::at(double t) const noexcept {
  const double tau = t - start_time_;
  if (phase_count_ == 0) return ProfileSample{std::clamp(start_.s, 0.0, length_), 0.0, 0.0, 0.0};
  if (tau <= 0.0) return ProfileSample{start_.s, start_.v, start_.a, 0.0};
  if (tau >= phase_end_[phase_count_ - 1]) return end_;
  int i = 0;
  while (phase_end_[i] <= tau) ++i;
  const double begin = i > 0 ? phase_end_[i - 1] : 0.0;
  ProfileSample x = advance(phase_start_[i], jerk_[i], tau - begin);
  x.s = std::clamp(x.s, 0.0, length_);
  x.v = std::max(x.v, 0.0);
  return x;
}

}  // namespace i2a::motion
