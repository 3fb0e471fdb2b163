#include "motion/blend_start.h"

#include <cmath>
#include <string>

namespace i2a::motion {

Status blend_start(const TrajectorySample& at_switch, const robot::JointVector& toward, TimedStart* out) {
  *out = TimedStart{};
  double speed2 = 0.0, accel2 = 0.0;
  for (int j = 0; j < robot::kArmDof; ++j) {
    if (!std::isfinite(at_switch.q[j]) || !std::isfinite(at_switch.dq[j]) || !std::isfinite(at_switch.ddq[j])) {
      return Status::error("blend: joint " + std::to_string(j + 1) + " of the switch state is not finite");
    }
    speed2 += at_switch.dq[j] * at_switch.dq[j];
    accel2 += at_switch.ddq[j] * at_switch.ddq[j];
  }
  const double c = std::sqrt(speed2);
  out->path.q = at_switch.q;
  if (c < kRestSpeed) {
    if (std::sqrt(accel2) > 1e-6) {
      return Status::error("blend: the switch state accelerates (" + std::to_string(std::sqrt(accel2)) +
                           " rad/s^2) at zero speed");
    }
    double norm2 = 0.0;
    for (int j = 0; j < robot::kArmDof; ++j) norm2 += (toward[j] - at_switch.q[j]) * (toward[j] - at_switch.q[j]);
    const double norm = std::sqrt(norm2);
    if (norm > 0.0 && std::isfinite(norm)) {
      for (int j = 0; j < robot::kArmDof; ++j) out->path.dq_ds[j] = (toward[j] - at_switch.q[j]) / norm;
    }
    return Status::ok();
  }
  double along = 0.0;
  for (int j = 0; j < robot::kArmDof; ++j) along += at_switch.dq[j] / c * at_switch.ddq[j];
  for (int j = 0; j < robot::kArmDof; ++j) {
    const double u = at_switch.dq[j] / c;
    out->path.dq_ds[j] = u;
    out->path.d2q_ds2[j] = (at_switch.ddq[j] - u * along) / (c * c);
  }
  out->v0 = c;
  out->a0 = along;
  return Status::ok();
}

}  // namespace i2a::motion
