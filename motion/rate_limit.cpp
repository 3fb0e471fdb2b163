#include "motion/rate_limit.h"

#include <algorithm>
#include <cmath>

#include "motion/joint_limits.h"

namespace i2a::motion {

robot::JointVector limit_rate(const robot::ArmModel& model, const robot::JointVector& commanded,
                              const CommandHistory& last, double dt) noexcept {
  const DerivativeLimits& limits = derivative_limits(model);
  const VelocityBounds bounds = velocity_bounds(model, last.q);
  robot::JointVector out = last.q;
  for (int j = 0; j < robot::kArmDof; ++j) {
    if (!std::isfinite(commanded[j])) continue;
    const double a_lim = limits.acceleration[j], j_lim = limits.jerk[j];
    const double velocity = (commanded[j] - last.q[j]) / dt;
    const double jerk = ((velocity - last.dq[j]) / dt - last.ddq[j]) / dt;
    double acceleration = last.ddq[j] + std::clamp(jerk, -j_lim, j_lim) * dt;
    // The acceleration from which the jerk limit can still bring the
    // velocity to rest at its bound.
    const double highest = std::min(a_lim, j_lim / a_lim * (bounds.upper[j] - last.dq[j]));
    const double lowest = std::max(-a_lim, j_lim / a_lim * (bounds.lower[j] - last.dq[j]));
    acceleration = std::clamp(acceleration, std::min(lowest, highest), std::max(lowest, highest));
    out[j] = last.q[j] + (last.dq[j] + acceleration * dt) * dt;
  }
  return out;
}

CommandHistory extrapolate(const CommandHistory& last, int ticks, double dt) noexcept {
  CommandHistory out = last;
  for (int k = 0; k < ticks; ++k) {
    for (int j = 0; j < robot::kArmDof; ++j) {
      out.dq[j] += out.ddq[j] * dt;
      out.q[j] += out.dq[j] * dt;
    }
  }
  return out;
}

CommandHistory next_history(const robot::JointVector& sent, const CommandHistory& last, double dt) noexcept {
  CommandHistory next;
  next.q = sent;
  for (int j = 0; j < robot::kArmDof; ++j) {
    next.dq[j] = (sent[j] - last.q[j]) / dt;
    next.ddq[j] = (next.dq[j] - last.dq[j]) / dt;
  }
  return next;
}

}  // namespace i2a::motion
