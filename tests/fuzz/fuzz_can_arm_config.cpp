// Fuzz target: the CAN arm config parser (targets/can/arm_config.h) must
// refuse bad text with an error and never crash; what it accepts must hold
// the invariants the arm relies on (models set, limits ordered and inside
// the motor range, acceleration and jerk limits positive and finite, gains
// in range, ids 11-bit and distinct).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "targets/can/arm_config.h"

namespace {

void check_motor(const i2a::can::MotorConfig& m) {
  if (m.model == nullptr) __builtin_trap();
  if (!(m.min_rad < m.max_rad) || !std::isfinite(m.min_rad) || !std::isfinite(m.max_rad)) __builtin_trap();
  if (std::fabs((m.min_rad - m.offset_rad) * m.direction) > m.model->p_max) __builtin_trap();
  if (std::fabs((m.max_rad - m.offset_rad) * m.direction) > m.model->p_max) __builtin_trap();
  if (!(m.max_velocity > 0.0 && m.max_velocity <= m.model->v_max)) __builtin_trap();
  if (!(m.kp >= 0.0 && m.kp <= m.model->kp_max && m.kd >= 0.0 && m.kd <= m.model->kd_max)) __builtin_trap();
  if (m.send_id > 0x7FF || m.recv_id > 0x7FF || m.send_id == m.recv_id) __builtin_trap();
  if (m.direction != 1 && m.direction != -1) __builtin_trap();
  // The planner and the loop's guard divide by these.
  if (!(std::isfinite(m.max_acceleration) && m.max_acceleration > 0.0)) __builtin_trap();
  if (!(std::isfinite(m.max_jerk) && m.max_jerk > 0.0)) __builtin_trap();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::string_view text(reinterpret_cast<const char*>(data), size);
  auto r = i2a::can::parse_arm_config(text, "fuzz");
  if (!r.is_ok()) {
    if (r.status().message().empty()) __builtin_trap();
    return 0;
  }
  const auto& c = r.value();
  if (c.joint_count == 0 || c.joint_count > i2a::can::kMaxCanJoints) __builtin_trap();
  for (size_t i = 0; i < c.joint_count; ++i) {
    check_motor(c.joints[i].motor);
    const auto& a = c.joints[i].axis;
    if (std::fabs(std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]) - 1.0) > 1e-9) __builtin_trap();
    if (c.joints[i].sphere_count > i2a::can::kMaxCollisionSpheres) __builtin_trap();
  }
  if (c.gripper.present) check_motor(c.gripper.motor);
  return 0;
}
