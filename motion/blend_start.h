// Where a new chunk's path starts so that switching to it keeps the joint
// velocity and acceleration continuous: from the running trajectory's
// sample (q, dq, ddq) at the switch tick.
//
// With c = |dq| (2-norm) and u = dq / c, the new path starts with
//   q(0) = q,  dq/ds(0) = u,  d2q/ds2(0) = (ddq - u (u . ddq)) / c^2
// and its profile with ds/dt = c, d2s/dt2 = u . ddq; then
//   dq/dt   = u c = dq
//   d2q/dt2 = d2q/ds2 c^2 + u (u . ddq) = ddq.
// At rest (dq and ddq zero) the path starts with dq/ds = the unit vector
// towards the first waypoint: the profile starts at rest, so the tangent
// adds nothing to the motion, and a single waypoint becomes the straight
// segment (motion/joint_path.h).
#pragma once

#include "common/status.h"
#include "motion/joint_path.h"
#include "motion/path_trajectory.h"

namespace i2a::motion {

struct TimedStart {
  PathStart path;
  double v0 = 0.0;  // ds/dt at the start
  double a0 = 0.0;  // d2s/dt2 at the start
};

inline constexpr double kRestSpeed = 1e-9;  // rad/s: below this (and at zero acceleration) the arm is at rest

// `toward` is the new path's first waypoint (used at rest only). Errors:
// non-finite state, or a state that is neither at rest nor moving (|dq|
// tiny with an acceleration: not reachable by a jerk-limited profile).
Status blend_start(const TrajectorySample& at_switch, const robot::JointVector& toward, TimedStart* out);

}  // namespace i2a::motion
