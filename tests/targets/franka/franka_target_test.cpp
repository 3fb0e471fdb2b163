// FrankaTarget against a simulated FCI server (libfranka's MockServer, as
// libfranka's own tests use it): a joint position motion goes through
// Robot::control with the handler's commands (first period 0, then >= 1
// ms) and MotionFinished on the last; a reflex during the motion comes
// back as the libfranka error it names; no server is a connection error
// naming the host; the ControlException messages map to the error names.
#include <gtest/gtest.h>

#include <atomic>
#include <thread>
#include <vector>

#include <research_interface/robot/error.h>

#include "mock_server.h"
#include "targets/franka/franka_target.h"

namespace i2a::targets {
namespace {

namespace ri = research_interface::robot;

class FixedHandler final : public TickHandler {
 public:
  explicit FixedHandler(int ticks) : ticks_(ticks) {}
  JointCommand on_tick(const RobotState& state, int elapsed) noexcept override {
    elapsed_.push_back(elapsed);
    last_time = state.time;
    JointCommand c;
    c.q = {0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0};
    c.motion_finished = static_cast<int>(elapsed_.size()) >= ticks_;
    return c;
  }
  std::vector<int> elapsed_;
  double last_time = 0.0;

 private:
  int ticks_;
};

std::unique_ptr<FrankaTarget> connect_local() {
  FrankaConfig config;
  config.host = "127.0.0.1";
  config.rt = control::RtMode::kOff;
  config.with_gripper = false;
  std::unique_ptr<FrankaTarget> target;
  const Status st = FrankaTarget::connect(config, &target);
  EXPECT_TRUE(st.is_ok()) << st.message();
  return target;
}

// Scripts the server for one motion: idle, then moving until `stop` is
// cleared, then (reflex ? a reflex abort : a normal end).
void script_motion(RobotMockServer& server, std::atomic_flag& keep_moving, bool reflex, uint32_t* move_id) {
  server
      .onSendUDP<ri::RobotState>([](ri::RobotState& s) {
        s.motion_generator_mode = ri::MotionGeneratorMode::kIdle;
        s.controller_mode = ri::ControllerMode::kOther;
        s.robot_mode = ri::RobotMode::kIdle;
      })
      .spinOnce()
      .waitForCommand<ri::Move>(
          [&server, &keep_moving, reflex, move_id](const ri::Move::Request&) {
            server
                .doForever([&server, &keep_moving]() {
                  const bool go_on = keep_moving.test_and_set();
                  if (go_on) {
                    server.onSendUDP<ri::RobotState>([](ri::RobotState& s) {
                      s.motion_generator_mode = ri::MotionGeneratorMode::kJointPosition;
                      s.controller_mode = ri::ControllerMode::kJointImpedance;
                      s.robot_mode = ri::RobotMode::kMove;
                    });
                    std::this_thread::yield();
                  }
                  return go_on;
                })
                .onSendUDP<ri::RobotState>([reflex](ri::RobotState& s) {
                  s.motion_generator_mode = ri::MotionGeneratorMode::kIdle;
                  s.controller_mode = ri::ControllerMode::kJointImpedance;
                  s.robot_mode = reflex ? ri::RobotMode::kReflex : ri::RobotMode::kIdle;
                  if (reflex) {
                    const auto error = static_cast<size_t>(ri::Error::kJointMotionGeneratorVelocityLimitsViolation);
                    s.reflex_reason[error] = true;
                  }
                })
                .sendResponse<ri::Move>(*move_id, [reflex]() {
                  return ri::Move::Response(reflex ? ri::Move::Status::kReflexAborted : ri::Move::Status::kSuccess);
                });
            if (reflex) {
              // libfranka cancels the aborted motion: StopMove, then a state.
              server
                  .waitForCommand<ri::StopMove>(
                      [](const ri::StopMove::Request&) { return ri::StopMove::Response(ri::StopMove::Status::kSuccess); })
                  .onSendUDP<ri::RobotState>([](ri::RobotState& s) {
                    s.motion_generator_mode = ri::MotionGeneratorMode::kIdle;
                    s.controller_mode = ri::ControllerMode::kJointImpedance;
                    s.robot_mode = ri::RobotMode::kReflex;
                  });
            }
            return ri::Move::Response(ri::Move::Status::kMotionStarted);
          },
          move_id)
      .spinOnce();
}

TEST(FrankaTarget, RunsAJointPositionMotionThroughRobotControl) {
  RobotMockServer server;
  std::unique_ptr<FrankaTarget> target = connect_local();
  ASSERT_NE(target, nullptr);
  std::atomic_flag keep_moving = ATOMIC_FLAG_INIT;
  keep_moving.test_and_set();
  uint32_t move_id = 0;
  script_motion(server, keep_moving, false, &move_id);

  class Stopping final : public TickHandler {
   public:
    Stopping(FixedHandler& inner, std::atomic_flag& flag) : inner_(inner), flag_(flag) {}
    JointCommand on_tick(const RobotState& s, int elapsed) noexcept override {
      JointCommand c = inner_.on_tick(s, elapsed);
      if (c.motion_finished) flag_.clear();
      return c;
    }
    FixedHandler& inner_;
    std::atomic_flag& flag_;
  };
  FixedHandler fixed(5);
  Stopping handler(fixed, keep_moving);
  EXPECT_EQ(target->run(handler), TargetError::kNone) << target->last_error_message();
  ASSERT_EQ(fixed.elapsed_.size(), 5u);
  EXPECT_EQ(fixed.elapsed_[0], 0);
  for (size_t i = 1; i < fixed.elapsed_.size(); ++i) EXPECT_GE(fixed.elapsed_[i], 1);
  // The server received our positions; the last ones say the motion ended.
  for (int i = 0; i < 4; ++i) {
    server
        .onReceiveRobotCommand([](const ri::RobotCommand& command) {
          const std::array<double, 7> expected = {0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0};
          EXPECT_EQ(command.motion.q_c, expected);
          EXPECT_FALSE(command.motion.motion_generation_finished);
        })
        .spinOnce();
  }
  server.onReceiveRobotCommand([](const ri::RobotCommand& command) { EXPECT_TRUE(command.motion.motion_generation_finished); })
      .spinOnce();
  server.ignoreUdpBuffer();
}

TEST(FrankaTarget, AReflexComesBackAsTheErrorItNames) {
  RobotMockServer server;
  std::unique_ptr<FrankaTarget> target = connect_local();
  ASSERT_NE(target, nullptr);
  std::atomic_flag keep_moving = ATOMIC_FLAG_INIT;
  keep_moving.test_and_set();
  uint32_t move_id = 0;
  script_motion(server, keep_moving, true, &move_id);

  class Forever final : public TickHandler {
   public:
    explicit Forever(std::atomic_flag& flag) : flag_(flag) {}
    JointCommand on_tick(const RobotState&, int) noexcept override {
      if (++ticks_ == 3) flag_.clear();  // the robot reflexes after 3 ticks
      return JointCommand{{0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0}, false};
    }
    std::atomic_flag& flag_;
    int ticks_ = 0;
  } handler(keep_moving);
  EXPECT_EQ(target->run(handler), TargetError::kJointMotionGeneratorVelocityLimitsViolation)
      << target->last_error_message();
  EXPECT_NE(target->last_error_message().find("joint_motion_generator_velocity_limits_violation"), std::string::npos);
  server.ignoreUdpBuffer();
}

TEST(FrankaTarget, NoServerIsAConnectionErrorNamingTheHost) {
  FrankaConfig config;
  config.host = "127.0.0.1";
  config.rt = control::RtMode::kOff;
  config.with_gripper = false;
  std::unique_ptr<FrankaTarget> target;
  const Status st = FrankaTarget::connect(config, &target);
  ASSERT_FALSE(st.is_ok());
  EXPECT_NE(st.message().find("franka '127.0.0.1': cannot connect"), std::string::npos) << st.message();
  EXPECT_EQ(target, nullptr);
}

TEST(FrankaTarget, ControlExceptionMessagesMapToLibfrankaNames) {
  EXPECT_EQ(FrankaTarget::classify_control_error(
                "libfranka: Move command aborted: motion aborted by reflex! [\"joint_motion_generator_acceleration_discontinuity\"]"),
            TargetError::kJointMotionGeneratorAccelerationDiscontinuity);
  EXPECT_EQ(FrankaTarget::classify_control_error("[\"communication_constraints_violation\"]"),
            TargetError::kCommunicationConstraintsViolation);
  EXPECT_EQ(FrankaTarget::classify_control_error("[\"joint_position_motion_generator_start_pose_invalid\"]"),
            TargetError::kJointPositionMotionGeneratorStartPoseInvalid);
  EXPECT_EQ(FrankaTarget::classify_control_error("something else"), TargetError::kControlError);
}

}  // namespace
}  // namespace i2a::targets
