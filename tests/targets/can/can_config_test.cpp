// The arm config: the OpenArm fixture parses to the documented values, and
// every kind of bad input is refused with a message naming the line or
// section, the key and what was expected.
#include <gtest/gtest.h>

#include <string>

#include "robot/arm_kinematics.h"
#include "targets/can/arm_config.h"
#include "targets/can/can_arm_kinematics.h"
#include "targets/can/can_arm_model.h"
#include "tests/test_paths.h"

namespace i2a::can {
namespace {

std::string fixture() { return std::string(I2A_TEST_SOURCE_DIR) + "/fixtures/can/openarm_v10.conf"; }

const char* kMinimal =
    "format = i2a-can-arm 1\n"
    "[bus]\n"
    "interface = vcan0\n"
    "[joint 1]\n"
    "model = DM4310\n"
    "send_id = 0x01\n"
    "recv_id = 0x11\n"
    "min_rad = -1\n"
    "max_rad = 1\n";

void expect_error(const std::string& text, const std::string& fragment) {
  auto r = parse_arm_config(text, "t.conf");
  ASSERT_FALSE(r.is_ok()) << "accepted:\n" << text;
  EXPECT_NE(r.status().message().find(fragment), std::string::npos)
      << "message '" << r.status().message() << "' lacks '" << fragment << "'";
  EXPECT_EQ(r.status().message().rfind("arm config 't.conf': ", 0), 0u) << r.status().message();
}

TEST(CanArmConfig, OpenArmFixture) {
  auto r = read_arm_config(fixture());
  ASSERT_TRUE(r.is_ok()) << r.status().message();
  const ArmConfig& c = r.value();
  EXPECT_EQ(c.name, "openarm-v10-right");
  EXPECT_EQ(c.bus.interface, "can0");
  EXPECT_TRUE(c.bus.fd);
  EXPECT_EQ(c.bus.data_bitrate, 5000000u);
  EXPECT_EQ(c.bus.reply_timeout_ns, 2000000);
  ASSERT_EQ(c.joint_count, 7u);
  EXPECT_STREQ(c.joints[0].motor.model->name, "DM8009");
  EXPECT_STREQ(c.joints[3].motor.model->name, "DM4340");
  EXPECT_STREQ(c.joints[6].motor.model->name, "DM4310");
  for (size_t i = 0; i < 7; ++i) {
    EXPECT_EQ(c.joints[i].motor.send_id, i + 1);
    EXPECT_EQ(c.joints[i].motor.recv_id, 0x11 + i);
  }
  EXPECT_EQ(c.joints[3].motor.direction, -1);
  EXPECT_EQ(c.joints[0].motor.max_velocity, 8.0);
  EXPECT_EQ(c.joints[2].motor.max_velocity, 10.0);  // DM4340's v_max by default
  // Acceleration and jerk limits by default: full speed in 0.5 s, full acceleration in 50 ms.
  EXPECT_EQ(c.joints[0].motor.max_acceleration, 16.0);
  EXPECT_EQ(c.joints[0].motor.max_jerk, 320.0);
  EXPECT_EQ(c.joints[2].motor.max_acceleration, 20.0);
  EXPECT_EQ(c.joints[2].sphere_count, 2u);
  EXPECT_DOUBLE_EQ(c.joints[1].axis[0], -1.0);
  ASSERT_TRUE(c.gripper.present);
  EXPECT_EQ(c.gripper.motor.send_id, 8u);
  EXPECT_EQ(c.gripper.open_rad, -1.0);
}

TEST(CanArmConfig, MinimalAndDefaults) {
  auto r = parse_arm_config(kMinimal, "t.conf");
  ASSERT_TRUE(r.is_ok()) << r.status().message();
  EXPECT_EQ(r->joint_count, 1u);
  EXPECT_FALSE(r->gripper.present);
  EXPECT_EQ(r->joints[0].motor.max_torque, 10.0);
  EXPECT_EQ(r->joints[0].motor.direction, 1);
  auto explicit_limits = parse_arm_config(std::string(kMinimal) + "max_acceleration = 4.5\nmax_jerk = 90\n", "t.conf");
  ASSERT_TRUE(explicit_limits.is_ok()) << explicit_limits.status().message();
  EXPECT_EQ(explicit_limits->joints[0].motor.max_acceleration, 4.5);
  EXPECT_EQ(explicit_limits->joints[0].motor.max_jerk, 90.0);
  // Comments, blank lines, CRLF and spaces are fine.
  std::string crlf;
  for (char ch : std::string(kMinimal)) {
    if (ch == '\n') crlf += "  # note\r\n\r\n";
    else crlf += ch;
  }
  EXPECT_TRUE(parse_arm_config(crlf, "t.conf").is_ok()) << parse_arm_config(crlf, "t.conf").status().message();
}

// The robot::ArmModel the target hands the loop, the planner and the check.
TEST(CanArmConfig, ArmModelFromTheConfig) {
  auto r = read_arm_config(fixture());
  ASSERT_TRUE(r.is_ok()) << r.status().message();
  const ArmConfig& c = r.value();
  auto m = arm_model_from_config(c);
  ASSERT_TRUE(m.is_ok()) << m.status().message();
  const robot::ArmModel& a = m.value();
  EXPECT_STREQ(a.name_cstr(), "openarm-v10-right");
  EXPECT_EQ(a.kinematics, robot::ArmKinematics::kSerialChain);
  EXPECT_EQ(a.velocity_rule, robot::VelocityRule::kConstant);
  for (size_t j = 0; j < 7; ++j) {
    EXPECT_EQ(a.lower[j], c.joints[j].motor.min_rad);
    EXPECT_EQ(a.upper[j], c.joints[j].motor.max_rad);
    EXPECT_EQ(a.max_velocity[j], c.joints[j].motor.max_velocity);
    EXPECT_EQ(a.max_acceleration[j], c.joints[j].motor.max_acceleration);
    EXPECT_EQ(a.max_jerk[j], c.joints[j].motor.max_jerk);
    EXPECT_EQ(a.chain.sphere_count[j], c.joints[j].sphere_count);
  }
  EXPECT_EQ(a.lower[3], 0.0);
  EXPECT_EQ(a.upper[3], 2.4);
  EXPECT_EQ(a.max_gripper_opening, 0.09);
  EXPECT_EQ(a.chain.spheres[2][1].center[2], 0.15);
  // Its kinematics are the config's.
  robot::JointVector q{};
  for (int j = 0; j < 7; ++j) q[j] = 0.5 * (a.lower[j] + a.upper[j]) + 0.1 * j;
  EXPECT_TRUE(robot::arm_tcp_pose(a, q).matrix() == can_forward_kinematics(c, q).tcp.matrix());
  // Named errors.
  ArmConfig short_arm = c;
  short_arm.joint_count = 6;
  auto e = arm_model_from_config(short_arm);
  ASSERT_FALSE(e.is_ok());
  EXPECT_NE(e.status().message().find("CAN arm 'openarm-v10-right': the arm model has 7 joints, the config 6"),
            std::string::npos) << e.status().message();
  ArmConfig long_name = c;
  long_name.name = std::string(60, 'n');
  e = arm_model_from_config(long_name);
  ASSERT_FALSE(e.is_ok());
  EXPECT_NE(e.status().message().find("name longer than 47 characters"), std::string::npos) << e.status().message();
}

TEST(CanArmConfig, NamedErrors) {
  const std::string m = kMinimal;
  expect_error("", "expected 'format = i2a-can-arm 1' first");
  expect_error("format = i2a-can-arm 2\n", "line 1: format: expected 'i2a-can-arm 1'");
  expect_error("[bus]\n", "line 1: the first setting must be 'format");
  expect_error("format = i2a-can-arm 1\n[bus]\n", "no [joint 1] section");
  expect_error(m + "[joint 3]\n", "line 10: [joint 3]: expected [joint 2] next");
  expect_error(m + "[joint 9]\n", "joint number in [joint 9]: expected 1 to 7");
  expect_error(m + "[wrist]\n", "unknown section [wrist]");
  expect_error(m + "[bus]\n", "section [bus] appears twice");
  expect_error(m + "[joint 2\n", "expected a section header");
  expect_error(m + "kp 3\n", "line 10: [joint 1] expected 'key = value'");
  expect_error(m + "kp = 3\nkp = 4\n", "line 11: [joint 1] key 'kp' appears twice");
  expect_error(m + "colour = red\n", "[joint 1] unknown key 'colour'");
  expect_error(m + "kp = fast\n", "[joint 1] kp: expected a finite number, got 'fast'");
  expect_error(m + "kp = nan\n", "kp: expected a finite number, got 'nan'");
  expect_error(m + "kp = 1e999\n", "kp: expected a finite number");
  expect_error(m + "kp = 501\n", "[joint 1]: kp must be in [0, 500");
  expect_error(m + "direction = 2\n", "direction: expected 1 or -1, got '2'");
  expect_error(m + "axis = 0 0 0\n", "axis: expected a non-zero vector");
  expect_error(m + "axis = 0 1\n", "axis: expected 3 finite numbers, got '0 1'");
  expect_error(m + "sphere = 0 0 0 -1\n", "sphere: radius must be in (0, 1] m");
  expect_error(m + "max_velocity = 31\n", "max_velocity must be in (0, 30");
  expect_error(m + "max_torque = 0\n", "max_torque must be in (0, 10");
  expect_error(m + "max_acceleration = 0\n", "[joint 1]: max_acceleration must be a positive number of rad/s^2");
  expect_error(m + "max_acceleration = -3\n", "max_acceleration must be a positive number");
  expect_error(m + "max_jerk = 0\n", "[joint 1]: max_jerk must be a positive number of rad/s^3");
  expect_error(m + "max_jerk = inf\n", "max_jerk: expected a finite number, got 'inf'");
  expect_error(m + "offset_rad = 12\n", "outside the DM4310 range");
  expect_error(m + "[joint 2]\nmodel = DM9999\n", "line 11: [joint 2] model: unknown motor model 'DM9999' (expected one of DM3507");
  expect_error(m + "[joint 2]\nmodel = DM4310\n", "[joint 2]: missing key 'send_id'");
  expect_error(std::string(kMinimal).replace(m.find("max_rad = 1"), 11, "max_rad = -2"), "min_rad must be below max_rad");
  expect_error(std::string(kMinimal).replace(m.find("send_id = 0x01"), 14, "send_id = 0x800"),
               "send_id: expected an integer in [0, 2047], got '0x800'");
  expect_error(std::string(kMinimal).replace(m.find("send_id = 0x01"), 14, "send_id = 0x11"),
               "send_id and recv_id must differ");
  expect_error(m + "[joint 2]\nmodel = DM4310\nsend_id = 1\nrecv_id = 0x12\nmin_rad = 0\nmax_rad = 1\n",
               "[joint 2]: CAN id already used by [joint 1]");
  expect_error(m + "[joint 2]\nmodel = DM4310\nsend_id = 0x11\nrecv_id = 0x12\nmin_rad = 0\nmax_rad = 1\n",
               "is the recv_id of [joint 1]");
  expect_error("format = i2a-can-arm 1\n[bus]\nfd = yes\n", "[bus] fd: expected true or false, got 'yes'");
  expect_error("format = i2a-can-arm 1\n[bus]\nfd = true\n[joint 1]\nmodel = DM4310\nsend_id = 1\nrecv_id = 2\n"
               "min_rad = 0\nmax_rad = 1\n",
               "fd = true needs data_bitrate");
  expect_error("format = i2a-can-arm 1\n[bus]\nreply_timeout_us = 10\n", "reply_timeout_us: expected an integer in [50, 100000]");
  expect_error("format = i2a-can-arm 1\n[bus]\ninterface = a_name_far_too_long\n", "interface: expected a name of 1 to 15");
  expect_error("format = i2a-can-arm 1\n[bus]\nmax_position_jump_rad = 0\n", "max_position_jump_rad: expected a value in (0, ");
  expect_error(m + "[gripper]\nmodel = DM4310\nsend_id = 8\nrecv_id = 0x18\nmin_rad = -1\nmax_rad = 0\n",
               "[gripper]: missing key 'open_rad' or 'closed_rad'");
  expect_error(m + "[gripper]\nmodel = DM4310\nsend_id = 8\nrecv_id = 0x18\nmin_rad = -1\nmax_rad = 0\nopen_rad = -2\n"
                   "closed_rad = 0\n",
               "open_rad and closed_rad must lie within [min_rad, max_rad]");
  expect_error("format = i2a-can-arm 1\nname = x\n", "key 'name' outside a section");
  EXPECT_FALSE(read_arm_config("/nonexistent/arm.conf").is_ok());
  EXPECT_NE(read_arm_config("/nonexistent/arm.conf").status().message().find("cannot open"), std::string::npos);
}

}  // namespace
}  // namespace i2a::can
