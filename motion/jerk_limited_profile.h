// JerkLimitedProfile: the path parameter s(t) of one chunk, a sequence of
// constant-jerk phases (an S-curve) from s = 0 with speed v0 >= 0 and
// acceleration a0 to s = length at rest, with |ds/dt| <= max(v0, V),
// |d2s/dt2| <= A and |d3s/dt3| <= J. s, its speed and its acceleration are
// continuous; the jerk is piecewise constant.
//
// |a0| may exceed A (a blend from a motion planned under other limits):
// the first phase only brings it down.
// The plan: bring a0 to zero (one phase), change speed to the peak vp
// (at most V) and back to zero with the classic 3-phase jerk-limited
// velocity changes, cruising at vp in between; vp is the largest that fits
// the length (bisection on the distance, which grows with vp). A stop
// from any sample (the watchdog's brake) is the same kind of plan.
//
// Fixed size, no allocation: sampling and stopping are noexcept and
// real-time safe; plan() allocates only for an error message.
#pragma once

#include <array>

#include "common/status.h"

namespace i2a::motion {

struct ProfileLimits {
  double velocity = 0.0;      // V, units of s per second
  double acceleration = 0.0;  // A
  double jerk = 0.0;          // J
};

struct ProfileSample {
  double s = 0.0, v = 0.0, a = 0.0, j = 0.0;
};

class JerkLimitedProfile {
 public:
  static constexpr int kMaxPhases = 8;

  Status plan(double length, double v0, double a0, const ProfileLimits& limits);
  // The quickest stop (same limits) from this profile's state at time t;
  // the result starts at time t (sample it with the same clock). Keeps the
  // remaining plan instead when the stop would run past the length (it
  // never leaves [0, length]).
  JerkLimitedProfile stopping_from(double t) const noexcept;

  ProfileSample at(double t) const noexcept;
  double start_time() const noexcept { return start_time_; }
  double end_time() const noexcept { return start_time_ + (phase_count_ > 0 ? phase_end_[phase_count_ - 1] : 0.0); }
  double length() const noexcept { return length_; }
  const ProfileLimits& limits() const noexcept { return limits_; }
  int phase_count() const noexcept { return phase_count_; }
  // Where the first speed change ends: from here on ds/dt <= V and
  // |d2s/dt2| <= A (before it, up to max(v0, its peak) and max(|a0|, A)).
  double settle_s() const noexcept;

 private:
  void add_phase(double duration, double jerk) noexcept;
  // Appends the phases from (v, a <= 0 after a first ramp) to rest.
  void add_stop(double v, double a) noexcept;
  // Appends the 3-phase change from speed `from` to `to`, both at a = 0.
  void add_speed_change(double from, double to) noexcept;
  void integrate() noexcept;

  ProfileLimits limits_{};
  double length_ = 0.0;
  double start_time_ = 0.0;
  ProfileSample start_{};
  ProfileSample end_{};  // at rest, where the last phase ends
  int phase_count_ = 0;
  int settle_phase_ = 0;
  std::array<double, kMaxPhases> phase_end_{};  // relative to start_time_
  std::array<double, kMaxPhases> jerk_{};
  std::array<ProfileSample, kMaxPhases> phase_start_{};  // state at each phase's start
};

// Distance and duration of the jerk-limited speed change from `from` to
// `to` starting and ending at zero acceleration (exposed for tests).
double speed_change_duration(double from, double to, double acceleration, double jerk) noexcept;
double speed_change_distance(double from, double to, double acceleration, double jerk) noexcept;

}  // namespace i2a::motion
