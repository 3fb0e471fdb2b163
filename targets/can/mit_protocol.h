// The MIT-mode frames of DaMiao DM-J and CubeMars AK motors (8 data bytes,
// standard 11-bit ids; sent as classic or as CAN FD frames of length 8).
//
// Host -> motor, id = the motor's command id:
//   special:  FF FF FF FF FF FF FF xx  (FC enable, FD disable, FE set zero,
//             FB clear error -- DaMiao only)
//   command:  D0..D1 position p[15:0]      D2 velocity v[11:4]
//             D3 v[3:0] | kp[11:8]         D4 kp[7:0]
//             D5 kd[11:4]                  D6 kd[3:0] | torque t[11:8]
//             D7 t[7:0]
// Motor -> host, id = the motor's feedback (master) id:
//   D0 DaMiao: id[3:0] | state << 4;  CubeMars: motor id
//   D1..D2 position p[15:0]   D3 velocity v[11:4]   D4 v[3:0] | t[11:8]
//   D5 t[7:0]
//   D6, D7 DaMiao: MOS and rotor temperature (deg C, unsigned);
//          CubeMars: temperature (deg C, signed) and error code.
// Quantisation: x -> floor((clamp(x) - min) * (2^bits - 1) / (max - min)),
// the vendors' float_to_uint (plus a 1e-6-step tolerance that makes
// quantise(dequantise(u)) == u for every u); u -> u * (max - min) /
// (2^bits - 1) + min.
// Layouts and sources: docs/can.md.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "targets/can/motor_models.h"

namespace i2a::can {

inline constexpr size_t kMitPayloadBytes = 8;
using MitPayload = std::array<uint8_t, kMitPayloadBytes>;

enum class SpecialCommand : uint8_t { kEnable = 0xFC, kDisable = 0xFD, kSetZero = 0xFE, kClearError = 0xFB };

struct MitCommand {
  double q = 0.0;    // rad, motor side
  double dq = 0.0;   // rad/s
  double kp = 0.0;   // N m / rad
  double kd = 0.0;   // N m s / rad
  double tau = 0.0;  // N m feed-forward
};

struct MotorFeedback {
  uint8_t motor_id = 0;    // DaMiao: low 4 bits of the command id; CubeMars: the full id byte
  uint8_t state = 0;       // DaMiao state nibble; CubeMars error code
  double q = 0.0, dq = 0.0, tau = 0.0;
  int16_t temp_mos_c = 0;     // DaMiao: driver (MOS); CubeMars: the one temperature
  int16_t temp_rotor_c = 0;   // DaMiao only; CubeMars copies temp_mos_c
};

enum class FeedbackDecode : uint8_t { kOk, kWrongLength, kWrongMotorId };

uint32_t quantise(double x, double lo, double hi, int bits);
double dequantise(uint32_t u, double lo, double hi, int bits);

MitPayload encode_special(SpecialCommand command);
// false (payload untouched) when any field is not finite; finite values are
// clamped to the model's ranges, as the vendors do.
bool encode_mit_command(const MotorModel& model, const MitCommand& command, MitPayload* payload);
// The command a motor reads back from a payload (the simulated motor uses it).
MitCommand decode_mit_command(const MotorModel& model, const uint8_t* data);
bool is_special_command(const uint8_t* data, size_t len, SpecialCommand* which);

// expected_id: the id the motor puts in D0 (see MotorFeedback::motor_id).
FeedbackDecode decode_feedback(const MotorModel& model, uint8_t expected_id, const uint8_t* data, size_t len,
                               MotorFeedback* out);
MitPayload encode_feedback(const MotorModel& model, const MotorFeedback& feedback);

// The id byte a motor with command id `command_id` writes into D0.
uint8_t feedback_id_byte(MotorFamily family, uint32_t command_id);
// DaMiao: 1 (enabled) is the running state, 0 disabled, 8..E faults, the
// rest unassigned (treated as faults). CubeMars: 0 no fault, 1..7 faults.
bool is_fault_state(MotorFamily family, uint8_t state);
bool is_enabled_state(MotorFamily family, uint8_t state);
const char* state_name(MotorFamily family, uint8_t state);

}  // namespace i2a::can
