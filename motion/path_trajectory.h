// PathTrajectory: a JointPath timed by a JerkLimitedProfile, the motion the
// 1 kHz loop commands: q(t) = path.position(s(t)).
//
// plan() picks the profile's limits (V per window of the path, A and J on
// s) from the path's derivative bounds D1 >= |dq/ds|, D2 >= |d2q/ds2|,
// D3 >= |d3q/ds3| (per joint, over each window: up to 32 stretches aligned
// to the knots, so a sharp turn slows only the stretch around it) so that,
// with v = ds/dt <= vs (the window's V), |a| <= A, |j| <= J along the
// profile, for every joint
//   |dq/dt|   <= D1 vs                      <= limit_scale * velocity limit
//   |d2q/dt2| <= D2 vs^2 + D1 A             <= limit_scale * acceleration limit
//   |d3q/dt3| <= D3 vs^3 + 3 D2 vs A + D1 J <= limit_scale * jerk limit.
// The velocity limit is the model's (FR3: position dependent) over the
// box the window stays in. A and J are the whole path's (as for a single
// limit); each window's V is the highest at which its own bounds keep all
// three inequalities with that A and J (at least the whole path's V). Since the bounds hold for the continuous motion,
// they hold for the 1 ms finite differences the Franka controller checks
// (a k-th difference is a k-th derivative at some point in between).
// Budget split: velocity up to the whole limit, half of the acceleration
// and a third of the jerk for each term. From a moving start (a blend), the
// stretch until the profile has settled to V is checked separately with
// its own top speed and acceleration, against half of the margin left by
// limit_scale (so a motion at its planned speed can continue).
//
// Fixed size (holds the path by value), no allocation after plan();
// sampling and stopping are noexcept and real-time safe.
#pragma once

#include <cstdint>

#include "common/status.h"
#include "motion/jerk_limited_profile.h"
#include "motion/joint_path.h"
#include "robot/arm_model.h"
#include "robot/joint_types.h"

namespace i2a::motion {

struct TrajectorySample {
  robot::JointVector q{}, dq{}, ddq{};  // rad, rad/s, rad/s^2
  double s = 0.0;
  bool finished = false;  // at the end of the profile, at rest
};

class PathTrajectory {
 public:
  static constexpr double kDefaultLimitScale = 0.9;

  // Times `path` starting with path speed v0 = ds/dt and a0 = d2s/dt2 (zero
  // for a start at rest). Errors name the joint or the reason.
  // `max_windows`: how many stretches of the path get a speed limit of
  // their own (1, the default: one limit for the whole path; up to
  // JerkLimitedProfile::kMaxWindows). When the per-window plan does not fit
  // (a fast start that must slow for a later window), the single-limit
  // plan is tried.
  Status plan(const JointPath& path, const robot::ArmModel& model, double v0 = 0.0, double a0 = 0.0,
              double limit_scale = kDefaultLimitScale, int max_windows = 1);

  // Time t in seconds since the trajectory's start.
  TrajectorySample at(double t) const noexcept;
  double duration() const noexcept { return profile_.end_time(); }
  // Replace the rest of the motion from t by the quickest stop on the same
  // path (the watchdog's brake); the limits still hold.
  void stop_from(double t) noexcept { profile_ = profile_.stopping_from(t); }

  const JointPath& path() const noexcept { return path_; }
  int windows_used() const noexcept { return profile_.window_count(); }
  const JerkLimitedProfile& profile() const noexcept { return profile_; }

 private:
  Status plan_windows(const JointPath& path, const robot::ArmModel& model, double v0, double a0, double limit_scale,
                      int max_windows);
  JointPath path_;
  JerkLimitedProfile profile_;
};

}  // namespace i2a::motion
