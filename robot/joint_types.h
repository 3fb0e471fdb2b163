// Joint-space types shared by the robot model, the collision check, the
// trajectory code and the 1 kHz loop: fixed sizes, no allocation.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

namespace i2a::robot {

inline constexpr int kArmDof = 7;
using JointVector = std::array<double, kArmDof>;

inline bool all_finite(const JointVector& v) noexcept {
  for (double x : v) {
    if (!std::isfinite(x)) return false;
  }
  return true;
}

// Franka Emika Panda (libfranka 0.9.x limits) or Franka Research 3 (0.13.x).
enum class RobotModel : uint8_t { kPanda, kFr3 };

}  // namespace i2a::robot
