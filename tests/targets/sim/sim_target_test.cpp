// SimTarget: every rule of the controller it imitates, each with
// libfranka's error name, the offending joint and value; the reflex state;
// missed ticks and the success rate; the libfranka-like state (O_T_EE from
// forward kinematics); the gripper's checks.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "motion/joint_limits.h"
#include "robot/franka_kinematics.h"
#include "robot/franka_model.h"
#include "targets/sim/sim_target.h"

namespace i2a::targets {
namespace {

using robot::JointVector;
using robot::RobotModel;

// A handler from a function of (tick, state) returning the command.
class FunctionHandler final : public TickHandler {
 public:
  explicit FunctionHandler(std::function<JointCommand(int64_t, const RobotState&, int)> f) : f_(std::move(f)) {}
  JointCommand on_tick(const RobotState& state, int elapsed) noexcept override {
    last_state = state;
    return f_(tick_++, state, elapsed);
  }
  RobotState last_state;

 private:
  std::function<JointCommand(int64_t, const RobotState&, int)> f_;
  int64_t tick_ = 0;
};

// Drives joint `joint` with a constant jerk `jerk` from rest for
// `jerk_ticks`, then constant acceleration, finishing after `ticks`.
JointCommand jerk_motion(const JointVector& q0, int joint, double jerk, int jerk_ticks, int64_t tick, int64_t ticks) {
  // Integrate per tick: a_k, v_k, q_k as the controller differences them.
  double q = 0.0, v = 0.0, a = 0.0;
  for (int64_t k = 1; k <= tick; ++k) {
    if (k <= jerk_ticks) a += jerk * 1e-3;
    v += a * 1e-3;
    q += v * 1e-3;
  }
  JointCommand c;
  c.q = q0;
  c.q[joint] += q;
  c.motion_finished = tick + 1 >= ticks;
  return c;
}

TEST(SimTarget, AcceptsAMotionInsideTheLimitsAndReportsTheState) {
  SimTarget sim(SimConfig{});
  const JointVector q0 = robot::kReadyPose;
  FunctionHandler handler([&](int64_t tick, const RobotState&, int) {
    return jerk_motion(q0, 0, 1000.0, 5, tick, 300);  // a = 5 rad/s^2 for 0.3 s: v = 1.5 rad/s
  });
  EXPECT_EQ(sim.run(handler), TargetError::kNone);
  EXPECT_EQ(sim.last_motion().ticks, 300);
  const RobotState& s = handler.last_state;
  EXPECT_NEAR(s.time, 0.299, 1e-12);
  EXPECT_GT(s.dq[0], 1.4);
  EXPECT_NEAR(s.ddq_d[0], 5.0, 1e-9);
  EXPECT_EQ(s.q, s.q_d);
  EXPECT_DOUBLE_EQ(s.control_command_success_rate, 1.0);
  const Eigen::Matrix4d pose = robot::tcp_pose(RobotModel::kPanda, s.q).matrix();
  for (int c = 0; c < 4; ++c) {
    for (int r = 0; r < 4; ++r) EXPECT_DOUBLE_EQ(s.O_T_EE[4 * c + r], pose(r, c));
  }
}

TEST(SimTarget, VelocityOverTheLimitIsAVelocityLimitsViolation) {
  for (const robot::ArmModel& model : {robot::panda_arm(), robot::fr3_arm()}) {
    SimConfig config;
    config.model = model;
    SimTarget sim(config);
    const JointVector q0 = robot::kReadyPose;
    // Joint 1 (2.175 / FR3 2.62 at q = 0): a = 8 rad/s^2 reached with jerk
    // 2000, held until the velocity passes the limit.
    FunctionHandler handler([&](int64_t tick, const RobotState&, int) { return jerk_motion(q0, 0, 2000, 4, tick, 2000); });
    EXPECT_EQ(sim.run(handler), TargetError::kJointMotionGeneratorVelocityLimitsViolation) << model.name_cstr();
    EXPECT_EQ(sim.last_motion().joint, 0);
    EXPECT_GT(sim.last_motion().value, sim.last_motion().limit);
    EXPECT_STREQ(target_error_name(TargetError::kJointMotionGeneratorVelocityLimitsViolation),
                 "joint_motion_generator_velocity_limits_violation");
  }
}

TEST(SimTarget, AnAccelerationOverTheLimitIsAVelocityDiscontinuity) {
  SimTarget sim(SimConfig{});
  const JointVector q0 = robot::kReadyPose;
  // One tick to 1 mrad: velocity 1 rad/s from rest, acceleration 1000.
  FunctionHandler handler([&](int64_t tick, const RobotState&, int) {
    JointCommand c;
    c.q = q0;
    if (tick >= 1) c.q[2] += 1e-3;
    return c;
  });
  EXPECT_EQ(sim.run(handler), TargetError::kJointMotionGeneratorVelocityDiscontinuity);
  EXPECT_EQ(sim.last_motion().joint, 2);
  EXPECT_NEAR(sim.last_motion().value, 1000.0, 1e-6);
  EXPECT_STREQ(target_error_name(TargetError::kJointMotionGeneratorVelocityDiscontinuity),
               "joint_motion_generator_velocity_discontinuity");
}

TEST(SimTarget, AJerkOverTheLimitIsAnAccelerationDiscontinuity) {
  SimTarget sim(SimConfig{});
  const JointVector q0 = robot::kReadyPose;
  // Joint 1: acceleration 10 rad/s^2 in one tick (inside its 15), so the
  // jerk is 10000 (over its 7500).
  FunctionHandler handler([&](int64_t tick, const RobotState&, int) { return jerk_motion(q0, 0, 10000.0, 1, tick, 50); });
  EXPECT_EQ(sim.run(handler), TargetError::kJointMotionGeneratorAccelerationDiscontinuity);
  EXPECT_EQ(sim.last_motion().joint, 0);
  EXPECT_STREQ(target_error_name(TargetError::kJointMotionGeneratorAccelerationDiscontinuity),
               "joint_motion_generator_acceleration_discontinuity");
}

TEST(SimTarget, LeavingTheJointRangeIsAPositionLimitsViolation) {
  SimConfig config;
  JointVector q0 = robot::kReadyPose;
  q0[0] = robot::joint_limits(RobotModel::kPanda).upper[0] - 1e-4;
  config.initial_q = q0;
  SimTarget sim(config);
  FunctionHandler handler([&](int64_t tick, const RobotState&, int) { return jerk_motion(q0, 0, 1000.0, 2, tick, 500); });
  EXPECT_EQ(sim.run(handler), TargetError::kJointMotionGeneratorPositionLimitsViolation);
  EXPECT_EQ(sim.last_motion().joint, 0);
  EXPECT_GT(sim.last_motion().value, sim.last_motion().limit);
}

TEST(SimTarget, AFirstCommandAwayFromTheArmIsAnInvalidStartPose) {
  SimTarget sim(SimConfig{});
  FunctionHandler handler([&](int64_t, const RobotState& s, int) {
    JointCommand c;
    c.q = s.q;
    c.q[4] += 1e-6;
    return c;
  });
  EXPECT_EQ(sim.run(handler), TargetError::kJointPositionMotionGeneratorStartPoseInvalid);
  EXPECT_EQ(sim.last_motion().joint, 4);
  EXPECT_STREQ(target_error_name(TargetError::kJointPositionMotionGeneratorStartPoseInvalid),
               "joint_position_motion_generator_start_pose_invalid");
}

TEST(SimTarget, NonFiniteCommandsAreRefused) {
  SimTarget sim(SimConfig{});
  FunctionHandler handler([&](int64_t tick, const RobotState& s, int) {
    JointCommand c;
    c.q = s.q;
    if (tick == 3) c.q[1] = NAN;
    return c;
  });
  EXPECT_EQ(sim.run(handler), TargetError::kNonFiniteCommand);
  EXPECT_EQ(sim.last_motion().joint, 1);
}

// Returns scripted elapsed-tick counts.
class ScriptedPacer final : public TickPacer {
 public:
  explicit ScriptedPacer(std::vector<int> script) : script_(std::move(script)) {}
  int wait_next_tick() noexcept override { return next_ < script_.size() ? script_[next_++] : 1; }

 private:
  std::vector<int> script_;
  size_t next_ = 0;
};

TEST(SimTarget, TwentyConsecutiveMissedTicksAreACommunicationViolation) {
  {
    // 19 missed ticks in a row (elapsed 20), twice: ridden out.
    ScriptedPacer pacer({1, 1, 20, 1, 1, 20, 1});
    SimConfig config;
    config.pacer = &pacer;
    SimTarget sim(config);
    FunctionHandler handler([&](int64_t tick, const RobotState& s, int) {
      JointCommand c;
      c.q = s.q;
      c.motion_finished = tick >= 9;
      return c;
    });
    EXPECT_EQ(sim.run(handler), TargetError::kNone);
    EXPECT_EQ(sim.last_motion().missed_ticks, 38);
    EXPECT_NEAR(handler.last_state.control_command_success_rate, 0.62, 1e-12);
    EXPECT_NEAR(handler.last_state.time, (9 + 38) * 1e-3, 1e-12);
  }
  {
    ScriptedPacer pacer({1, 1, 10, 11});  // 9 + 10 = 19 missed: fine
    SimConfig config;
    config.pacer = &pacer;
    SimTarget sim(config);
    FunctionHandler handler([&](int64_t tick, const RobotState& s, int) {
      JointCommand c;
      c.q = s.q;
      c.motion_finished = tick >= 6;
      return c;
    });
    EXPECT_EQ(sim.run(handler), TargetError::kNone);
  }
  {
    ScriptedPacer pacer({1, 21});  // 20 missed in a row
    SimConfig config;
    config.pacer = &pacer;
    SimTarget sim(config);
    FunctionHandler handler([&](int64_t, const RobotState& s, int) { return JointCommand{s.q, false}; });
    EXPECT_EQ(sim.run(handler), TargetError::kCommunicationConstraintsViolation);
    EXPECT_STREQ(target_error_name(TargetError::kCommunicationConstraintsViolation),
                 "communication_constraints_violation");
  }
}

TEST(SimTarget, AfterAnErrorTheRobotRefusesMotionUntilRecovered) {
  SimTarget sim(SimConfig{});
  FunctionHandler bad([&](int64_t, const RobotState& s, int) {
    JointCommand c{s.q, false};
    c.q[0] += 0.1;
    return c;
  });
  EXPECT_EQ(sim.run(bad), TargetError::kJointPositionMotionGeneratorStartPoseInvalid);
  FunctionHandler good([&](int64_t, const RobotState& s, int) { return JointCommand{s.q, true}; });
  EXPECT_EQ(sim.run(good), TargetError::kControlError);
  EXPECT_EQ(sim.recover(), TargetError::kNone);
  EXPECT_EQ(sim.run(good), TargetError::kNone);
}

TEST(SimTarget, GripperChecksItsCommands) {
  SimTarget sim(SimConfig{});
  GripperCommand move{GripperCommand::Kind::kMove, 0.04};
  EXPECT_EQ(sim.gripper(move), TargetError::kNone);
  EXPECT_DOUBLE_EQ(sim.gripper_width(), 0.04);
  GripperCommand grasp{GripperCommand::Kind::kGrasp, 0.02};
  EXPECT_EQ(sim.gripper(grasp), TargetError::kNone);
  EXPECT_TRUE(sim.gripper_holding());
  EXPECT_EQ(sim.gripper(GripperCommand{GripperCommand::Kind::kMove, 0.2}), TargetError::kGripperError);
  EXPECT_EQ(sim.gripper(GripperCommand{GripperCommand::Kind::kMove, NAN}), TargetError::kGripperError);
  GripperCommand no_force{GripperCommand::Kind::kGrasp, 0.02};
  no_force.force = 0.0;
  EXPECT_EQ(sim.gripper(no_force), TargetError::kGripperError);
  EXPECT_EQ(sim.gripper(GripperCommand{GripperCommand::Kind::kHoming}), TargetError::kNone);
  EXPECT_DOUBLE_EQ(sim.gripper_width(), 0.08);
  EXPECT_FALSE(sim.gripper_holding());
}

TEST(SimTarget, EveryErrorHasALibfrankaStyleName) {
  for (int e = 0; e < kTargetErrorCount; ++e) {
    const std::string name = target_error_name(static_cast<TargetError>(e));
    EXPECT_FALSE(name.empty());
    EXPECT_EQ(name.find(' '), std::string::npos);
    EXPECT_NE(name, "unknown_error");
  }
}

}  // namespace
}  // namespace i2a::targets
