// JerkLimitedProfile: the path parameter s(t) of one chunk, a sequence of
// constant-jerk phases (S-curves) from s = 0 with speed v0 >= 0 and
// acceleration a0 to s = length at rest, with |d2s/dt2| <= A, |d3s/dt3| <= J
// and a speed limit that may differ from one stretch of the path to the
// next (SpeedWindow: windows cover [0, length] in order; a path's sharp
// turn limits only the windows around it). s, its speed and its
// acceleration are continuous; the jerk is piecewise constant.
//
// |a0| may exceed A and v0 the first window's limit (a blend from a motion
// planned under other limits): the first speed change only brings them
// down, and the caller checks that stretch (settle_s) with its own speed.
//
// The plan: bring a0 to zero (one phase), then cruise at a plateau speed
// per block of windows, joined by the classic 3-phase jerk-limited speed
// changes between zero-acceleration plateaus, ending at rest. A change
// between two blocks lies inside the faster one, next to their boundary,
// so the speed never exceeds a window's limit inside it. Plateaus start at
// their windows' limits and are lowered (bisection; the needed distance
// grows with the speed) or merged with a slower neighbour until every
// block holds its speed changes, slowest failing block first (a block's
// room depends only on its slower neighbours). With one window this is
// the single S-curve: peak vp <= V, the largest that fits the length.
// A stop from any sample (the watchdog's brake) is the same kind of plan,
// kept only if it respects every window it enters (else the remaining
// plan, which does, is kept).
//
// Fixed size, no allocation: sampling and stopping are noexcept and
// real-time safe; plan() allocates only for an error message.
#pragma once

#include <array>
#include <span>

#include "common/status.h"

namespace i2a::motion {

struct ProfileLimits {
  double velocity = 0.0;      // V, units of s per second (the largest window limit)
  double acceleration = 0.0;  // A
  double jerk = 0.0;          // J
};

// The stretch of the path up to end_s (from the previous window's end, or
// 0) and its speed limit.
struct SpeedWindow {
  double end_s = 0.0;
  double velocity = 0.0;
};

struct ProfileSample {
  double s = 0.0, v = 0.0, a = 0.0, j = 0.0;
};

class JerkLimitedProfile {
 public:
  static constexpr int kMaxWindows = 32;
  // One phase to zero acceleration, then per block a plateau and at most
  // one 3-phase speed change at each block boundary and at the end.
  static constexpr int kMaxPhases = 1 + kMaxWindows + 3 * (kMaxWindows + 1);

  // One speed limit for the whole length.
  Status plan(double length, double v0, double a0, const ProfileLimits& limits);
  // A speed limit per window (1 to kMaxWindows, increasing end_s, the last
  // at `length`, each limit finite and positive).
  Status plan(double length, double v0, double a0, double acceleration, double jerk,
              std::span<const SpeedWindow> windows);
  // The quickest stop (same limits) from this profile's state at time t;
  // the result starts at time t (sample it with the same clock). Keeps the
  // remaining plan instead when the stop would run past the length or
  // faster than a window it enters allows (it never leaves [0, length]).
  JerkLimitedProfile stopping_from(double t) const noexcept;

  ProfileSample at(double t) const noexcept;
  double start_time() const noexcept { return start_time_; }
  double end_time() const noexcept { return start_time_ + (phase_count_ > 0 ? phase_end_[phase_count_ - 1] : 0.0); }
  double length() const noexcept { return length_; }
  const ProfileLimits& limits() const noexcept { return limits_; }
  int phase_count() const noexcept { return phase_count_; }
  int window_count() const noexcept { return window_count_; }
  const SpeedWindow& window(int i) const noexcept { return windows_[i]; }
  // The speed limit of the window holding s.
  double speed_limit_at(double s) const noexcept;
  // Where the first speed change ends, and the plateau speed it reaches:
  // from here on ds/dt stays within each window's limit and |d2s/dt2| <= A
  // (before it, up to max(v0, its peak) and max(|a0|, A)).
  double settle_s() const noexcept;
  double settle_speed() const noexcept;

 private:
  struct Block {
    double begin = 0.0, end = 0.0, speed = 0.0;
  };
  // Lowers / merges the blocks' plateau speeds until each holds its speed
  // changes (false: not even the slowest plan fits).
  bool fit_blocks(double d0, double v1);
  double block_need(int k, double d0, double v1) const noexcept;
  void add_phase(double duration, double jerk) noexcept;
  // Appends the phases from (v, a <= 0 after a first ramp) to rest.
  void add_stop(double v, double a) noexcept;
  // Appends the 3-phase change from speed `from` to `to`, both at a = 0.
  void add_speed_change(double from, double to) noexcept;
  void integrate() noexcept;
  // Time at which the plan reaches s (bisection; s(t) never decreases).
  double time_at_s(double s) const noexcept;

  ProfileLimits limits_{};
  double length_ = 0.0;
  double start_time_ = 0.0;
  ProfileSample start_{};
  ProfileSample end_{};  // at rest, where the last phase ends
  int phase_count_ = 0;
  int settle_phase_ = 0;
  int window_count_ = 0;
  int block_count_ = 0;
  double settle_end_s_ = 0.0;  // settle_s() of the plan (kept by its stops)
  double settle_top_ = 0.0;    // the top speed up to there
  std::array<SpeedWindow, kMaxWindows> windows_{};
  std::array<Block, kMaxWindows> blocks_{};
  std::array<double, kMaxPhases> phase_end_{};  // relative to start_time_
  std::array<double, kMaxPhases> jerk_{};
  std::array<ProfileSample, kMaxPhases> phase_start_{};  // state at each phase's start
};

// Distance and duration of the jerk-limited speed change from `from` to
// `to` starting and ending at zero acceleration (exposed for tests).
double speed_change_duration(double from, double to, double acceleration, double jerk) noexcept;
double speed_change_distance(double from, double to, double acceleration, double jerk) noexcept;

}  // namespace i2a::motion
