// Joint velocity / acceleration / jerk limits of an arm (robot/arm_model.h)
// as the planner and the rate limiter apply them, and as its controller
// (the simulator, a CAN target) checks them. For the Franka these are the
// motion generator's, as libfranka applies them (rate_limiting.h; the
// numbers are in robot/franka_model.cpp):
//   - Panda (libfranka 0.9.2): velocity 2.175 (joints 1-4) / 2.61 (5-7)
//     rad/s less kLimitEps and the margin for 3 lost packets at full
//     acceleration; acceleration 15, 7.5, 10, 12.5, 15, 20, 20 rad/s^2; jerk
//     7500, 3750, 5000, 6250, 7500, 10000, 10000 rad/s^3, each less kLimitEps.
//   - FR3 (libfranka 0.13): acceleration 10, jerk 5000 on every joint (less
//     kLimitEps); the velocity limits depend on the joint position (they
//     shrink to zero towards the position limits: libfranka's
//     computeUpperLimitsJointVelocity / computeLowerLimitsJointVelocity,
//     each bounded by kLimitEps inside).
// A CAN arm's come from its config (targets/can/arm_config.h, docs/can.md).
// Pure functions on fixed-size types: usable from the 1 kHz loop.
#pragma once

#include "robot/arm_model.h"
#include "robot/joint_types.h"

namespace i2a::motion {

inline constexpr double kTickSeconds = 1e-3;  // libfranka's kDeltaT
inline constexpr double kLimitEps = 1e-3;     // libfranka's kLimitEps

struct DerivativeLimits {
  robot::JointVector acceleration;  // rad/s^2
  robot::JointVector jerk;          // rad/s^3
};
// The planner's and the rate limiter's: the nominal ones less limit_eps.
DerivativeLimits derivative_limits(const robot::ArmModel& model) noexcept;

// Velocity bounds at joint position q: lower_j(q) <= dq_j <= upper_j(q),
// lower <= 0 <= upper. The planner's: the nominal bound less limit_eps and,
// for a constant bound, less lost_packet_ticks ticks at full acceleration.
// Constant for the Panda.
struct VelocityBounds {
  robot::JointVector lower, upper;
};
VelocityBounds velocity_bounds(const robot::ArmModel& model, const robot::JointVector& q) noexcept;

// The largest |dq_j| allowed everywhere in the box [q_lower, q_upper]: the
// upper bound at the box's top (it falls with q) and the lower bound at its
// bottom (its magnitude rises with q). Used to time a whole path at once.
robot::JointVector velocity_limit_over(const robot::ArmModel& model, const robot::JointVector& q_lower,
                                       const robot::JointVector& q_upper) noexcept;

// The robot controller's own limits, which libfranka's sit inside: the
// nominal values without kLimitEps and without the Panda's lost-packet
// margin. The simulator (targets/sim) rejects what exceeds these.
DerivativeLimits controller_derivative_limits(const robot::ArmModel& model) noexcept;
VelocityBounds controller_velocity_bounds(const robot::ArmModel& model, const robot::JointVector& q) noexcept;

}  // namespace i2a::motion
