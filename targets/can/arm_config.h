// The CAN arm's configuration: the bus, N joint motors (1..kMaxCanJoints) and
// an optional gripper motor, each with its model, ids, limits, direction,
// offset, gains and the URDF-like joint frame the kinematic model uses.
// Text format (documented in docs/can.md, example fixtures/can/openarm_v10.conf):
//
//   # comment
//   format = i2a-can-arm 1
//   [bus]
//   interface = can0
//   ...
//   [joint 1]
//   model = DM8009
//   ...
//   [gripper]
//   ...
//
// parse_arm_config() accepts only this format; every error names the line,
// the section and key, and what was expected.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "common/status.h"
#include "targets/can/motor_models.h"

namespace i2a::can {

inline constexpr size_t kMaxCanJoints = 7;
inline constexpr size_t kMaxCollisionSpheres = 4;  // per link

struct CollisionSphere {
  std::array<double, 3> center{};  // m, in the link frame (after the joint)
  double radius = 0.0;
};

struct MotorConfig {
  const MotorModel* model = nullptr;
  uint32_t send_id = 0;   // command id (11-bit)
  uint32_t recv_id = 0;   // feedback id the motor answers with
  int direction = 1;      // +1 / -1: joint = direction * motor + offset
  double offset_rad = 0.0;
  double min_rad = 0.0, max_rad = 0.0;   // joint-side limits
  double max_velocity = 0.0;             // rad/s, joint side (default: the model's v_max)
  // The planner's and the rate limiter's limits for this joint (the loop
  // drives the arm with them, robot::ArmModel). Defaults, derived from
  // max_velocity: full speed in 0.5 s (2 * max_velocity per s) and full
  // acceleration in 50 ms (20 * max_acceleration per s).
  double max_acceleration = 0.0;         // rad/s^2
  double max_jerk = 0.0;                 // rad/s^3
  double max_torque = 0.0;               // N m (default: the model's t_max)
  double kp = 0.0, kd = 0.0;             // default MIT gains
};

struct JointConfig {
  MotorConfig motor;
  // Joint frame relative to the previous link (URDF <origin xyz rpy> and <axis>).
  std::array<double, 3> origin_xyz{}, origin_rpy{};
  std::array<double, 3> axis{0.0, 0.0, 1.0};
  std::array<CollisionSphere, kMaxCollisionSpheres> spheres{};
  size_t sphere_count = 0;
};

struct GripperConfig {
  bool present = false;
  MotorConfig motor;
  double open_rad = 0.0, closed_rad = 0.0;  // motor angle (joint side) fully open / closed
  double max_width_m = 0.08;                // opening at open_rad (width is linear in the angle)
  std::array<double, 3> tool_xyz{}, tool_rpy{};  // flange -> tool centre point
};

struct BusConfig {
  std::string interface = "can0";
  bool fd = false;
  uint32_t bitrate = 1000000;
  uint32_t data_bitrate = 0;       // CAN FD data phase; 0 when fd is off
  int64_t reply_timeout_ns = 1000000;   // each motor must answer within this after the command
  double max_position_jump_rad = 0.05;  // between two consecutive feedbacks of one motor
  double feedback_margin_rad = 0.05;    // feedback beyond the joint limits by more is out of range
  int max_temperature_c = 80;           // hotter feedback is a fault
  double stop_kd = 1.0;                 // damping of the zero-velocity stop command
};

struct ArmConfig {
  std::string name;
  BusConfig bus;
  std::array<JointConfig, kMaxCanJoints> joints{};
  size_t joint_count = 0;
  GripperConfig gripper;
  std::array<double, 3> base_xyz{}, base_rpy{};  // world -> arm base
};

Result<ArmConfig> parse_arm_config(std::string_view text, const std::string& source_name);
Result<ArmConfig> read_arm_config(const std::string& path);

}  // namespace i2a::can
