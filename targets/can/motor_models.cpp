#include "targets/can/motor_models.h"

#include <array>

namespace i2a::can {
namespace {

constexpr std::array<MotorModel, 19> kModels = {{
    // DaMiao DM-J, firmware defaults (OpenArm: DM8009 J1-J2, DM4340 J3-J4, DM4310 J5-J7 and gripper).
    {"DM3507", MotorFamily::kDamiao, 12.5, 50.0, 5.0, 500.0, 5.0},
    {"DM4310", MotorFamily::kDamiao, 12.5, 30.0, 10.0, 500.0, 5.0},
    {"DM4310_48V", MotorFamily::kDamiao, 12.5, 50.0, 10.0, 500.0, 5.0},
    {"DM4340", MotorFamily::kDamiao, 12.5, 10.0, 28.0, 500.0, 5.0},
    {"DM4340_48V", MotorFamily::kDamiao, 12.5, 10.0, 28.0, 500.0, 5.0},
    {"DM6006", MotorFamily::kDamiao, 12.5, 45.0, 20.0, 500.0, 5.0},
    {"DM8006", MotorFamily::kDamiao, 12.5, 45.0, 40.0, 500.0, 5.0},
    {"DM8009", MotorFamily::kDamiao, 12.5, 45.0, 54.0, 500.0, 5.0},
    {"DM10010L", MotorFamily::kDamiao, 12.5, 25.0, 200.0, 500.0, 5.0},
    {"DM10010", MotorFamily::kDamiao, 12.5, 20.0, 200.0, 500.0, 5.0},
    {"DMH3510", MotorFamily::kDamiao, 12.5, 280.0, 1.0, 500.0, 5.0},
    {"DMH6215", MotorFamily::kDamiao, 12.5, 45.0, 10.0, 500.0, 5.0},
    {"DMG6220", MotorFamily::kDamiao, 12.5, 45.0, 10.0, 500.0, 5.0},
    // CubeMars AK series, MIT mode limits from the AK driver manual.
    {"AK10-9", MotorFamily::kCubeMars, 12.5, 50.0, 65.0, 500.0, 5.0},
    {"AK60-6", MotorFamily::kCubeMars, 12.5, 45.0, 15.0, 500.0, 5.0},
    {"AK70-10", MotorFamily::kCubeMars, 12.5, 50.0, 25.0, 500.0, 5.0},
    {"AK80-6", MotorFamily::kCubeMars, 12.5, 76.0, 12.0, 500.0, 5.0},
    {"AK80-9", MotorFamily::kCubeMars, 12.5, 50.0, 18.0, 500.0, 5.0},
    {"AK80-64", MotorFamily::kCubeMars, 12.5, 8.0, 144.0, 500.0, 5.0},
}};

}  // namespace

std::span<const MotorModel> motor_models() { return kModels; }

const MotorModel* find_motor_model(std::string_view name) {
  for (const MotorModel& m : kModels) {
    if (name == m.name) return &m;
  }
  return nullptr;
}

}  // namespace i2a::can
