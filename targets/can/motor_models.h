// MIT-mode motor models and the ranges their packed integers span.
//
// An MIT command or feedback value x in [-max, max] (kp in [0, kp_max], kd
// in [0, kd_max]) travels as an unsigned integer of 16 bits (position) or 12
// bits (the rest). The ranges are the firmware defaults (PMAX, VMAX, TMAX);
// a motor reconfigured with other ranges needs its own entry. Sources are
// listed in docs/can.md (DaMiao DM-J manuals as used by OpenArm's
// openarm_can; CubeMars AK series driver manual).
#pragma once

#include <cstdint>
#include <span>
#include <string_view>

namespace i2a::can {

enum class MotorFamily : uint8_t {
  kDamiao,   // DM-J: feedback D0 = motor id | state << 4, D6/D7 MOS and rotor temperature
  kCubeMars  // AK: feedback D0 = motor id, D6 temperature, D7 error code
};

struct MotorModel {
  const char* name;
  MotorFamily family;
  double p_max;   // rad
  double v_max;   // rad/s
  double t_max;   // N m
  double kp_max;  // N m / rad
  double kd_max;  // N m s / rad
};

// nullptr when unknown.
const MotorModel* find_motor_model(std::string_view name);
std::span<const MotorModel> motor_models();

}  // namespace i2a::can
