#include "motion/joint_limits.h"

#include <algorithm>
#include <cmath>

namespace i2a::motion {
namespace {

using robot::JointVector;
using robot::kArmDof;

double position_bound(const robot::PositionVelocityRule& rule, double distance) {
  return std::min(rule.cap, std::max(0.0, std::sqrt(std::max(0.0, rule.gain * distance)) - rule.offset));
}

DerivativeLimits limits_less(const robot::ArmModel& model, double margin) noexcept {
  DerivativeLimits limits{};
  for (int j = 0; j < kArmDof; ++j) {
    limits.acceleration[j] = model.max_acceleration[j] - margin;
    limits.jerk[j] = model.max_jerk[j] - margin;
  }
  return limits;
}

}  // namespace

DerivativeLimits derivative_limits(const robot::ArmModel& model) noexcept {
  return limits_less(model, model.limit_eps);
}

DerivativeLimits controller_derivative_limits(const robot::ArmModel& model) noexcept {
  return limits_less(model, 0.0);
}

VelocityBounds controller_velocity_bounds(const robot::ArmModel& model, const JointVector& q) noexcept {
  VelocityBounds bounds{};
  for (int j = 0; j < kArmDof; ++j) {
    if (model.velocity_rule == robot::VelocityRule::kConstant) {
      bounds.upper[j] = model.max_velocity[j];
      bounds.lower[j] = -model.max_velocity[j];
    } else {
      const robot::PositionVelocityRule& rule = model.position_velocity[j];
      bounds.upper[j] = position_bound(rule, rule.upper_stop - q[j]);
      bounds.lower[j] = -position_bound(rule, q[j] - rule.lower_stop);
    }
  }
  return bounds;
}

VelocityBounds velocity_bounds(const robot::ArmModel& model, const JointVector& q) noexcept {
  VelocityBounds bounds{};
  for (int j = 0; j < kArmDof; ++j) {
    if (model.velocity_rule == robot::VelocityRule::kConstant) {
      const double v = model.max_velocity[j] - model.limit_eps -
                       model.lost_packet_ticks * kTickSeconds * model.max_acceleration[j];
      bounds.upper[j] = v;
      bounds.lower[j] = -v;
    } else {
      const robot::PositionVelocityRule& rule = model.position_velocity[j];
      // libfranka 0.13 subtracts kLimitEps after clamping, so a bound at a
      // stop is -limit_eps: nothing may move there.
      bounds.upper[j] = position_bound(rule, rule.upper_stop - q[j]) - model.limit_eps;
      bounds.lower[j] = -position_bound(rule, q[j] - rule.lower_stop) + model.limit_eps;
    }
  }
  return bounds;
}

JointVector velocity_limit_over(const robot::ArmModel& model, const JointVector& q_lower,
                                const JointVector& q_upper) noexcept {
  const VelocityBounds at_top = velocity_bounds(model, q_upper);
  const VelocityBounds at_bottom = velocity_bounds(model, q_lower);
  JointVector limit{};
  for (int j = 0; j < kArmDof; ++j) limit[j] = std::max(0.0, std::min(at_top.upper[j], -at_bottom.lower[j]));
  return limit;
}

}  // namespace i2a::motion
