// A counting allocator (the pattern of tests/runtime/zero_allocation_test.cpp)
// proves that the CAN hot path allocates nothing: 2000 CanArm cycles, a
// 2000-tick CanRobotTarget motion and the simulated motors answering them
// (the counter is process-wide, so the motors' thread is counted too).
// Under ASan/TSan the sanitizer owns malloc; the counting tests then skip.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <new>

#include "targets/can/can_arm.h"
#include "targets/can/can_robot_target.h"
#include "tests/targets/can/sim_bus.h"

#include "tests/common/counting_allocator.h"

namespace i2a::can {
namespace {

TEST(CanZeroAllocation, CounterSeesAllocations) {
  if (!I2A_COUNTING_ALLOCATOR) GTEST_SKIP() << "counting allocator disabled under sanitizers";
  g_allocations.store(0);
  g_counting.store(true);
  void* m = std::malloc(10);
  auto* v = new int(3);
  g_counting.store(false);
  std::free(m);
  delete v;
  EXPECT_EQ(g_allocations.load(), 2);
}

TEST(CanZeroAllocation, ArmCycles) {
  if (!I2A_COUNTING_ALLOCATOR) GTEST_SKIP() << "counting allocator disabled under sanitizers";
  const ArmConfig c = testing::openarm_config();
  testing::SimBus bus(c);
  CanArm arm(c, bus.host());
  CanArmState s;
  ASSERT_TRUE(arm.enable(&s).is_ok());
  CanArmCommand cmd;
  for (size_t i = 0; i < arm.motor_count(); ++i) {
    const MotorConfig& m = i < c.joint_count ? c.joints[i].motor : c.gripper.motor;
    cmd.motors[i] = MitCommand{std::clamp(s.motors[i].q, m.min_rad, m.max_rad), 0.0, m.kp, m.kd, 0.0};
  }
  g_allocations.store(0);
  g_counting.store(true);
  bool ok = true;
  for (int t = 0; t < 2000 && ok; ++t) ok = arm.cycle(cmd, &s);
  arm.safe_stop();
  g_counting.store(false);
  EXPECT_TRUE(ok) << arm.fault().message.data();
  EXPECT_EQ(g_allocations.load(), 0);
}

class HoldHandler final : public targets::TickHandler {
 public:
  targets::JointCommand on_tick(const targets::RobotState& state, int) noexcept override {
    if (tick_ == 0) q0_ = state.q;
    targets::JointCommand c;
    for (int j = 0; j < robot::kArmDof; ++j) c.q[j] = q0_[j] + 0.02 * (1 - std::cos(tick_ * 1e-3 * 6.283));
    c.motion_finished = ++tick_ >= 2000;
    return c;
  }

 private:
  int tick_ = 0;
  robot::JointVector q0_{};
};

TEST(CanZeroAllocation, TargetMotion) {
  if (!I2A_COUNTING_ALLOCATOR) GTEST_SKIP() << "counting allocator disabled under sanitizers";
  const ArmConfig c = testing::openarm_config();
  testing::SimBus bus(c);
  auto target = testing::make_target(bus, c);
  ASSERT_NE(target, nullptr);
  HoldHandler h;
  g_allocations.store(0);
  g_counting.store(true);
  const targets::TargetError e = target->run(h);
  g_counting.store(false);
  EXPECT_EQ(e, targets::TargetError::kNone) << target->last_fault().message.data();
  EXPECT_EQ(g_allocations.load(), 0);
}

}  // namespace
}  // namespace i2a::can
