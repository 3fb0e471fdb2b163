#include "motion/joint_limits.h"

#include <algorithm>
#include <cmath>

namespace i2a::motion {
namespace {

using robot::JointVector;
using robot::kArmDof;

// Panda: a velocity this much below the nominal maximum still leaves room
// for 3 packets lost at full acceleration (libfranka 0.9.2).
constexpr double kPandaLostPackets = 3.0;

constexpr JointVector kPandaAcceleration = {15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0};
constexpr JointVector kPandaJerk = {7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0};
constexpr JointVector kPandaNominalVelocity = {2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61};

// FR3 velocity bound per joint, as a function of the distance d to the
// position it approaches: min(cap, max(0, sqrt(max(0, gain * d)) - offset)).
// The upper bound approaches upper_stop, the lower one lower_stop (the
// lower bound is the negated formula at distance q - lower_stop).
struct Fr3VelocityRule {
  double cap, offset, gain, upper_stop, lower_stop;
};
constexpr std::array<Fr3VelocityRule, kArmDof> kFr3Velocity = {{
    {2.62, 0.30, 12.0, 2.75010, -2.75010},
    {2.62, 0.20, 5.17, 1.79180, -1.79180},
    {2.62, 0.20, 7.00, 2.90650, -2.90650},
    {2.62, 0.30, 8.00, -0.14580, -3.04810},
    {5.26, 0.35, 34.0, 2.81010, -2.81010},
    {4.18, 0.35, 11.0, 4.52050, 0.54092},
    {5.26, 0.35, 34.0, 3.01960, -3.01960},
}};

double fr3_bound(const Fr3VelocityRule& rule, double distance) {
  return std::min(rule.cap, std::max(0.0, std::sqrt(std::max(0.0, rule.gain * distance)) - rule.offset));
}

constexpr JointVector kFr3Acceleration = {10, 10, 10, 10, 10, 10, 10};
constexpr JointVector kFr3Jerk = {5000, 5000, 5000, 5000, 5000, 5000, 5000};

constexpr DerivativeLimits make_limits(const JointVector& acceleration, const JointVector& jerk, double margin) {
  DerivativeLimits limits{};
  for (int j = 0; j < kArmDof; ++j) {
    limits.acceleration[j] = acceleration[j] - margin;
    limits.jerk[j] = jerk[j] - margin;
  }
  return limits;
}

// Namespace-scope constants: no guarded static initialisation (a lock) on
// the 1 kHz path.
constexpr DerivativeLimits kPandaLimits = make_limits(kPandaAcceleration, kPandaJerk, kLimitEps);
constexpr DerivativeLimits kFr3Limits = make_limits(kFr3Acceleration, kFr3Jerk, kLimitEps);
constexpr DerivativeLimits kPandaController = make_limits(kPandaAcceleration, kPandaJerk, 0.0);
constexpr DerivativeLimits kFr3Controller = make_limits(kFr3Acceleration, kFr3Jerk, 0.0);

}  // namespace

const DerivativeLimits& derivative_limits(robot::RobotModel model) noexcept {
  return model == robot::RobotModel::kPanda ? kPandaLimits : kFr3Limits;
}

const DerivativeLimits& controller_derivative_limits(robot::RobotModel model) noexcept {
  return model == robot::RobotModel::kPanda ? kPandaController : kFr3Controller;
}

VelocityBounds controller_velocity_bounds(robot::RobotModel model, const JointVector& q) noexcept {
  VelocityBounds bounds{};
  for (int j = 0; j < kArmDof; ++j) {
    if (model == robot::RobotModel::kPanda) {
      bounds.upper[j] = kPandaNominalVelocity[j];
      bounds.lower[j] = -kPandaNominalVelocity[j];
    } else {
      const Fr3VelocityRule& rule = kFr3Velocity[j];
      bounds.upper[j] = fr3_bound(rule, rule.upper_stop - q[j]);
      bounds.lower[j] = -fr3_bound(rule, q[j] - rule.lower_stop);
    }
  }
  return bounds;
}

VelocityBounds velocity_bounds(robot::RobotModel model, const JointVector& q) noexcept {
  VelocityBounds bounds{};
  for (int j = 0; j < kArmDof; ++j) {
    if (model == robot::RobotModel::kPanda) {
      const double v = kPandaNominalVelocity[j] - kLimitEps -
                       kPandaLostPackets * kTickSeconds * kPandaAcceleration[j];
      bounds.upper[j] = v;
      bounds.lower[j] = -v;
    } else {
      const Fr3VelocityRule& rule = kFr3Velocity[j];
      // libfranka 0.13 subtracts kLimitEps (no lost-packet margin) after
      // clamping, so a bound at a stop is -kLimitEps: nothing may move there.
      bounds.upper[j] = fr3_bound(rule, rule.upper_stop - q[j]) - kLimitEps;
      bounds.lower[j] = -fr3_bound(rule, q[j] - rule.lower_stop) + kLimitEps;
    }
  }
  return bounds;
}

JointVector velocity_limit_over(robot::RobotModel model, const JointVector& q_lower,
                                const JointVector& q_upper) noexcept {
  const VelocityBounds at_top = velocity_bounds(model, q_upper);
  const VelocityBounds at_bottom = velocity_bounds(model, q_lower);
  JointVector limit{};
  for (int j = 0; j < kArmDof; ++j) limit[j] = std::max(0.0, std::min(at_top.upper[j], -at_bottom.lower[j]));
  return limit;
}

}  // namespace i2a::motion
