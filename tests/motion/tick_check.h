// What the Franka controller checks, on a stream of 1 ms joint position
// commands: backward finite differences give velocity, acceleration and
// jerk; each is compared with the model's limits (FR3 velocity: at the
// commanded position). Returns the worst ratio to the limit (<= 1: inside)
// and where it happened. Shared by the motion, control and sim tests.
#pragma once

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "motion/joint_limits.h"
#include "robot/joint_types.h"

namespace i2a::motion::testing {

struct TickCheck {
  double velocity = 0.0, acceleration = 0.0, jerk = 0.0;  // worst |value| / limit
  int velocity_tick = -1, acceleration_tick = -1, jerk_tick = -1;
  bool finite = true;
  bool inside() const { return finite && velocity <= 1.0 && acceleration <= 1.0 && jerk <= 1.0; }
  std::string describe() const {
    return "velocity " + std::to_string(velocity) + " at tick " + std::to_string(velocity_tick) + ", acceleration " +
           std::to_string(acceleration) + " at tick " + std::to_string(acceleration_tick) + ", jerk " +
           std::to_string(jerk) + " at tick " + std::to_string(jerk_tick);
  }
};

// `ticks` starts with the arm at rest: the first sample is held for the
// three ticks before it (as the controller saw the robot standing).
inline TickCheck check_ticks(const robot::ArmModel& model, const std::vector<robot::JointVector>& ticks) {
  TickCheck out;
  if (ticks.empty()) return out;
  std::vector<robot::JointVector> q(3, ticks.front());
  q.insert(q.end(), ticks.begin(), ticks.end());
  const DerivativeLimits& limits = derivative_limits(model);
  const double dt = kTickSeconds;
  robot::JointVector v_prev{}, a_prev{};
  for (size_t k = 1; k < q.size(); ++k) {
    const VelocityBounds bounds = velocity_bounds(model, q[k - 1]);
    for (int j = 0; j < robot::kArmDof; ++j) {
      if (!std::isfinite(q[k][j])) out.finite = false;
      const double v = (q[k][j] - q[k - 1][j]) / dt;
      const double a = (v - v_prev[j]) / dt;
      const double jerk = (a - a_prev[j]) / dt;
      const double v_limit = v >= 0.0 ? bounds.upper[j] : -bounds.lower[j];
      const int tick = static_cast<int>(k) - 3;
      auto note = [tick](double ratio, double* worst, int* at) {
        if (ratio > *worst) {
          *worst = ratio;
          *at = tick;
        }
      };
      note(v_limit > 0.0 ? std::abs(v) / v_limit : (v == 0.0 ? 0.0 : 1e9), &out.velocity, &out.velocity_tick);
      note(std::abs(a) / limits.acceleration[j], &out.acceleration, &out.acceleration_tick);
      note(std::abs(jerk) / limits.jerk[j], &out.jerk, &out.jerk_tick);
      v_prev[j] = v;
      a_prev[j] = a;
    }
  }
  return out;
}

}  // namespace i2a::motion::testing
