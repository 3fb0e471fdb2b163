// The project's 1 kHz loop (control/: ControlLoop + ChunkPlanner) driving the
// CAN arm through the RobotTarget interface, unchanged: a keypose chunk from
// rest is followed to its goal on the simulated OpenArm over the socketpair
// bus, the gripper action of the chunk fires, and a bus fault mid-motion ends
// the run with the safe stop.
#include <gtest/gtest.h>

#include <cmath>
#include <utility>

#include "control/chunk_planner.h"
#include "control/control_loop.h"
#include "targets/can/can_robot_target.h"
#include "tests/targets/can/sim_bus.h"

namespace i2a::can {
namespace {

using robot::JointVector;

// Plays the inference side before each tick: heartbeat, one keypose at tick 5.
class KeyposeDriver final : public targets::TickHandler {
 public:
  KeyposeDriver(control::ControlLoop& loop, control::ChunkPlanner& planner, JointVector goal, int64_t ticks)
      : loop_(loop), planner_(planner), goal_(goal), ticks_(ticks) {}
  targets::JointCommand on_tick(const targets::RobotState& state, int elapsed) noexcept override {
    tick_ += elapsed;
    loop_.heartbeat();
    if (tick_ >= 5 && !submitted_) {
      control::SubmitResult r;
      const std::pair<int, targets::GripperCommand> close{0, targets::GripperCommand{targets::GripperCommand::Kind::kMove, 0.02}};
      submit_status_ = planner_.submit(std::span<const JointVector>(&goal_, 1), tick_, state.q, &r,
                                       std::span<const std::pair<int, targets::GripperCommand>>(&close, 1));
      submitted_ = true;
    }
    last_ = state;
    targets::JointCommand c = loop_.on_tick(state, elapsed);
    if (tick_ >= ticks_) c.motion_finished = true;
    return c;
  }
  Status submit_status_;
  targets::RobotState last_;

 private:
  control::ControlLoop& loop_;
  control::ChunkPlanner& planner_;
  JointVector goal_;
  int64_t ticks_, tick_ = 0;
  bool submitted_ = false;
};

// The planner checks paths against the Franka's joint ranges (the interface
// has no per-target limits yet, docs/can.md): OpenArm's joint 4 runs in
// [0, 2.4] rad, outside the Panda's [-3.07, -0.07], so these tests count it
// the other way round (direction +1 on the motor whose config says -1: the
// same motor angles, joint 4 in [-2.4, -0.1]).
ArmConfig franka_compatible(ArmConfig c) {
  MotorConfig& m = c.joints[3].motor;
  m.direction = 1;
  m.min_rad = -2.4;
  m.max_rad = -0.1;
  return c;
}

JointVector goal_from(const JointVector& q) {
  JointVector g = q;
  g[0] += 0.3;
  g[1] += 0.2;
  g[3] += 0.25;
  g[5] += 0.1;
  return g;
}

TEST(CanControlLoop, KeyposeReachedThroughTheRobotTarget) {
  const ArmConfig c = franka_compatible(testing::openarm_config());
  testing::SimBus bus(c);
  CanTargetConfig tc;
  tc.arm = c;
  tc.transport = bus.host();
  auto target = CanRobotTarget::create(tc);
  ASSERT_TRUE(target.is_ok()) << target.status().message();
  targets::RobotState s;
  ASSERT_EQ(target.value()->read_once(&s), targets::TargetError::kNone);
  control::ControlLoop loop(control::LoopConfig{target.value()->model()});
  control::ChunkPlanner planner(loop, control::PlannerConfig{target.value()->model()});
  const JointVector goal = goal_from(s.q);
  KeyposeDriver driver(loop, planner, goal, 4000);
  ASSERT_EQ(target.value()->run(driver), targets::TargetError::kNone) << target.value()->last_fault().message.data();
  ASSERT_TRUE(driver.submit_status_.is_ok()) << driver.submit_status_.message();
  EXPECT_EQ(loop.counters().chunks_switched.load(), 1);
  EXPECT_EQ(loop.counters().limit_interventions.load(), 0);
  for (int j = 0; j < robot::kArmDof; ++j) {
    EXPECT_NEAR(driver.last_.q_d[j], goal[j], 1e-9) << "joint " << j;
    EXPECT_NEAR(driver.last_.q[j], goal[j], 0.01) << "joint " << j;  // the motors settle on their PD gains
  }
  // The chunk's gripper action waits in the loop's mailbox for the gripper thread.
  const targets::GripperCommand* front = loop.gripper_commands().front();
  ASSERT_NE(front, nullptr);
  const targets::GripperCommand g = *front;
  loop.gripper_commands().pop();
  EXPECT_EQ(target.value()->gripper(g), targets::TargetError::kNone);
  EXPECT_NEAR(target.value()->gripper_width(), 0.02, 0.003);
}

TEST(CanControlLoop, BusFaultMidMotionStopsSafely) {
  ArmConfig c = franka_compatible(testing::openarm_config());
  SimFault f;
  f.kind = SimFaultKind::kErrorState;
  f.motor = 2;
  f.after_commands = 600;
  testing::SimBus bus(c, f);
  CanTargetConfig tc;
  tc.arm = c;
  tc.transport = bus.host();
  auto target = CanRobotTarget::create(tc);
  ASSERT_TRUE(target.is_ok()) << target.status().message();
  targets::RobotState s;
  ASSERT_EQ(target.value()->read_once(&s), targets::TargetError::kNone);
  control::ControlLoop loop(control::LoopConfig{target.value()->model()});
  control::ChunkPlanner planner(loop, control::PlannerConfig{target.value()->model()});
  KeyposeDriver driver(loop, planner, goal_from(s.q), 4000);
  EXPECT_EQ(target.value()->run(driver), targets::TargetError::kControlError);
  EXPECT_EQ(target.value()->last_fault().kind, BusFaultKind::kMotorError);
  const SimulatedMotors& sim = bus.finish();
  for (size_t i = 0; i < sim.motor_count(); ++i) {
    EXPECT_EQ(sim.motor(i).last_kinds[0], ReceivedKind::kDisable) << i;
    EXPECT_EQ(sim.motor(i).last_mit.kp, 0.0) << i;
  }
}

}  // namespace
}  // namespace i2a::can
