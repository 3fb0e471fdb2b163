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
  if (!(limits.velocity > 0.0) || !std::isfinite(limits.velocity)) {
    phase_count_ = 0;
    return Status::error("time parameterisation: limits must be finite and positive, got V " +
                         std::to_string(limits.velocity) + ", A " + std::to_string(limits.acceleration) + ", J " +
                         std::to_string(limits.jerk));
  }
  const SpeedWindow one{length, limits.velocity};
  return plan(length, v0, a0, limits.acceleration, limits.jerk, std::span<const SpeedWindow>(&one, 1));
}

double JerkLimitedProfile::block_need(int k, double d0, double v1) const noexcept {
  const double a_max = limits_.acceleration, j_max = limits_.jerk;
  const double u = blocks_[k].speed;
  double need = 0.0;
  if (k == 0) {
    need += d0 + speed_change_distance(v1, u, a_max, j_max);
  } else if (blocks_[k - 1].speed < u) {
    need += speed_change_distance(blocks_[k - 1].speed, u, a_max, j_max);
  }
  if (k == block_count_ - 1) {
    need += speed_change_distance(u, 0.0, a_max, j_max);
  } else if (blocks_[k + 1].speed < u) {
    need += speed_change_distance(u, blocks_[k + 1].speed, a_max, j_max);
  }
  return need;
}

bool JerkLimitedProfile::fit_blocks(double d0, double v1) {
  // Exact (no slack): a plateau that needs more than its room would end the
  // plan past the length.
  auto fits = [&](int k) { return block_need(k, d0, v1) <= blocks_[k].end - blocks_[k].begin; };
  auto merge = [&](int i) {  // blocks i and i + 1 become one, at the slower speed
    blocks_[i].end = blocks_[i + 1].end;
    blocks_[i].speed = std::min(blocks_[i].speed, blocks_[i + 1].speed);
    for (int k = i + 1; k + 1 < block_count_; ++k) blocks_[k] = blocks_[k + 1];
    --block_count_;
  };
  // Largest speed in [lo, hi] at which block k fits (fits at lo).
  auto highest_fitting = [&](int k, double lo, double hi) {
    for (int i = 0; i < 100 && hi - lo > 1e-15 * hi; ++i) {
      const double mid = 0.5 * (lo + hi);
      blocks_[k].speed = mid;
      (fits(k) ? lo : hi) = mid;
    }
    blocks_[k].speed = lo;
  };
  for (int iteration = 0; iteration < 8 * kMaxWindows * kMaxWindows; ++iteration) {
    int k = -1;
    for (int i = 0; i < block_count_; ++i) {
      if (!fits(i) && (k < 0 || blocks_[i].speed < blocks_[k].speed)) k = i;
    }
    if (k < 0) return true;
    Block& b = blocks_[k];
    const double speed = b.speed;
    if (k == 0 && v1 >= speed) {
      // The start slows into this block: it needs more room, not a lower
      // plateau. Join the next block; alone, settle lower than the limit
      // (slowing straight to rest is the shortest; the distance is
      // continuous in the plateau speed).
      if (block_count_ > 1) {
        merge(0);
        continue;
      }
      b.speed = 0.0;
      if (!fits(0)) return false;
      highest_fitting(0, 0.0, speed);
      continue;
    }
    // The slower neighbours (the start, the final stop) bound how low it goes.
    const double left = k == 0 ? v1 : blocks_[k - 1].speed;
    const double right = k == block_count_ - 1 ? 0.0 : blocks_[k + 1].speed;
    const double floor = std::max(left < speed ? left : 0.0, right < speed ? right : 0.0);
    b.speed = floor;
    if (fits(k)) {
      highest_fitting(k, floor, speed);
      continue;
    }
    const bool left_is_floor = left < speed && left >= (right < speed ? right : 0.0);
    if (left_is_floor && k > 0) {
      merge(k - 1);
    } else if (!left_is_floor && k < block_count_ - 1) {
      merge(k);
    } else if (left_is_floor && k == 0) {
      b.speed = v1;  // now the start case above
    } else {
      return false;  // the final stop alone does not fit
    }
  }
  return false;
}

Status JerkLimitedProfile::plan(double length, double v0, double a0, double acceleration, double jerk,
                                std::span<const SpeedWindow> windows) {
  phase_count_ = 0;
  settle_phase_ = 0;
  start_time_ = 0.0;
  length_ = 0.0;
  window_count_ = 0;
  block_count_ = 0;
  if (!std::isfinite(length) || !std::isfinite(v0) || !std::isfinite(a0) || length < 0.0 || v0 < 0.0) {
    return Status::error("time parameterisation: expected a finite length >= 0 and start speed >= 0, got length " +
                         std::to_string(length) + ", speed " + std::to_string(v0) + ", acceleration " +
                         std::to_string(a0));
  }
  if (!(acceleration > 0.0 && jerk > 0.0) || !std::isfinite(acceleration) || !std::isfinite(jerk)) {
    return Status::error("time parameterisation: limits must be finite and positive, got A " +
                         std::to_string(acceleration) + ", J " + std::to_string(jerk));
  }
  if (windows.empty() || windows.size() > static_cast<size_t>(kMaxWindows)) {
    return Status::error("time parameterisation: expected 1 to " + std::to_string(kMaxWindows) +
                         " speed windows, got " + std::to_string(windows.size()));
  }
  double v_top = 0.0, previous_end = 0.0;
  for (size_t i = 0; i < windows.size(); ++i) {
    const SpeedWindow& w = windows[i];
    const bool last = i + 1 == windows.size();
    if (!(w.velocity > 0.0) || !std::isfinite(w.velocity) || !std::isfinite(w.end_s) || w.end_s < previous_end ||
        (last && std::abs(w.end_s - length) > 1e-12 * (1.0 + length))) {
      return Status::error("time parameterisation: speed window " + std::to_string(i) + " (end " +
                           std::to_string(w.end_s) + ", limit " + std::to_string(w.velocity) +
                           "): limits must be finite and positive, ends increasing up to the length " +
                           std::to_string(length));
    }
    windows_[i] = w;
    previous_end = w.end_s;
    v_top = std::max(v_top, w.velocity);
  }
  window_count_ = static_cast<int>(windows.size());
  windows_[static_cast<size_t>(window_count_ - 1)].end_s = length;
  limits_ = ProfileLimits{v_top, acceleration, jerk};
  length_ = length;
  start_ = ProfileSample{0.0, v0, a0, 0.0};
  const double j_max = jerk;
  // Bring the acceleration to zero first.
  double v1 = v0, d0 = 0.0;
  if (a0 != 0.0) {
    const double t = std::abs(a0) / j_max, ramp = a0 > 0.0 ? -j_max : j_max;
    v1 = v0 + a0 * t + 0.5 * ramp * t * t;
    d0 = v0 * t + 0.5 * a0 * t * t + ramp * t * t * t / 6.0;
    if (v1 < -1e-9) {
      phase_count_ = 0;
      return Status::error("time parameterisation: start speed " + std::to_string(v0) + " with acceleration " +
                           std::to_string(a0) + " cannot come to zero acceleration without reversing");
    }
    v1 = std::max(v1, 0.0);
    add_phase(t, ramp);
  }
  // Blocks: runs of windows with the same limit.
  double begin = 0.0;
  for (int i = 0; i < window_count_; ++i) {
    if (block_count_ > 0 && blocks_[block_count_ - 1].speed == windows_[i].velocity) {
      blocks_[block_count_ - 1].end = windows_[i].end_s;
    } else {
      blocks_[block_count_++] = Block{begin, windows_[i].end_s, windows_[i].velocity};
    }
    begin = windows_[i].end_s;
  }
  const double first_limit = blocks_[0].speed;
  if (!fit_blocks(d0, v1)) {
    phase_count_ = 0;
    if (v1 > first_limit) {
      return Status::error("time parameterisation: the path (" + std::to_string(length) + ") is too short to slow from " +
                           std::to_string(v1) + " to the path's speed limit " + std::to_string(first_limit) +
                           " and stop");
    }
    return Status::error("time parameterisation: the path (" + std::to_string(length) +
                         ") is too short to stop from start speed " + std::to_string(v0));
  }
  for (int k = 0; k < block_count_; ++k) {
    const double u = blocks_[k].speed;
    if (k == 0) {
      add_speed_change(v1, u);
      settle_phase_ = phase_count_;
    } else if (blocks_[k - 1].speed < u) {
      add_speed_change(blocks_[k - 1].speed, u);
    }
    const double cruise = blocks_[k].end - blocks_[k].begin - block_need(k, d0, v1);
    if (u > 1e-12) add_phase(std::max(0.0, cruise) / u, 0.0);
    if (k == block_count_ - 1) {
      add_speed_change(u, 0.0);
    } else if (blocks_[k + 1].speed < u) {
      add_speed_change(u, blocks_[k + 1].speed);
    }
  }
  integrate();
  settle_end_s_ = settle_s();
  settle_top_ = std::max({v0, a0 > 0.0 ? v0 + 0.5 * a0 * a0 / j_max : v0, settle_speed()});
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

double JerkLimitedProfile::speed_limit_at(double s) const noexcept {
  for (int i = 0; i < window_count_; ++i) {
    if (s <= windows_[i].end_s) return windows_[i].velocity;
  }
  return window_count_ > 0 ? windows_[window_count_ - 1].velocity : 0.0;
}

double JerkLimitedProfile::settle_speed() const noexcept {
  return settle_phase_ < phase_count_ ? phase_start_[settle_phase_].v : 0.0;
}

double JerkLimitedProfile::time_at_s(double s) const noexcept {
  double lo = start_time_, hi = end_time();
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    (at(mid).s < s ? lo : hi) = mid;
  }
  return hi;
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
  stop.window_count_ = window_count_;
  stop.windows_ = windows_;
  stop.settle_end_s_ = settle_end_s_;
  stop.settle_top_ = settle_top_;
  stop.add_stop(stop.start_.v, stop.start_.a);
  stop.integrate();
  if (stop.end_.s >= length_) return *this;
  // Every window the stop passes through allows its speed (the plan's
  // settling stretch was checked at its own top speed). The stop's speed
  // rises only while a positive acceleration is taken out (its first
  // phase), then falls: the fastest point of a stretch is that peak or an end.
  const double s_from = stop.start_.s, s_to = stop.end_.s;
  const bool rising = stop.start_.a > 0.0 && stop.phase_count_ > 1;
  const double s_peak = rising ? stop.phase_start_[1].s : s_from;
  const double v_peak = rising ? stop.phase_start_[1].v : stop.start_.v;
  double w_begin = 0.0;
  for (int i = 0; i < window_count_; ++i) {
    const double w_end = windows_[i].end_s;
    const double lo = std::max(w_begin, s_from), hi = std::min(w_end, s_to);
    w_begin = w_end;
    if (lo > hi) continue;
    double v_max;
    if (s_peak >= lo && s_peak <= hi) {
      v_max = v_peak;
    } else {
      v_max = stop.at(stop.time_at_s(s_peak < lo ? lo : hi)).v;
    }
    const double allowed = lo < settle_end_s_ ? std::max(windows_[i].velocity, settle_top_) : windows_[i].velocity;
    if (v_max > allowed * (1.0 + 1e-9)) return *this;
  }
  return stop;
}

ProfileSample JerkLimitedProfile::at(double t) const noexcept {
  const double tau = t - start_time_;
  if (phase_count_ == 0) return ProfileSample{std::clamp(start_.s, 0.0, length_), 0.0, 0.0, 0.0};
  if (tau <= 0.0) return ProfileSample{start_.s, start_.v, start_.a, 0.0};
  if (tau >= phase_end_[phase_count_ - 1]) return end_;
  const int i = static_cast<int>(std::upper_bound(phase_end_.begin(), phase_end_.begin() + phase_count_, tau) -
                                 phase_end_.begin());
  const double begin = i > 0 ? phase_end_[i - 1] : 0.0;
  ProfileSample x = advance(phase_start_[i], jerk_[i], tau - begin);
  x.s = std::clamp(x.s, 0.0, length_);
  x.v = std::max(x.v, 0.0);
  return x;
}

}  // namespace i2a::motion
