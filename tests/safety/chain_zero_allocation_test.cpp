// The per-state work of the check on a CAN arm's chain that must not touch
// the heap: forward kinematics, posing the 28-at-most FCL spheres
// (RobotGeometry::set_state, bounding boxes included) and the IK on the
// chain. (FCL's narrow-phase queries allocate inside FCL: the check runs
// beside inference, not in the 1 kHz loop; docs/safety.md.)
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "common/splitmix64.h"
#include "robot/arm_kinematics.h"
#include "safety/inverse_kinematics.h"
#include "safety/robot_geometry.h"
#include "targets/can/arm_config.h"
#include "targets/can/can_arm_model.h"
#include "tests/test_paths.h"

#include "tests/common/counting_allocator.h"

namespace i2a::safety {
namespace {

TEST(ChainZeroAllocation, PosingTheSpheresAndTheIkAllocateNothing) {
  if (!I2A_COUNTING_ALLOCATOR) GTEST_SKIP() << "the sanitizer owns malloc; allocation counting runs in the Release build";
  Result<can::ArmConfig> config = can::read_arm_config(i2a::testing::source_dir() + "/fixtures/can/openarm_v10.conf");
  ASSERT_TRUE(config.is_ok()) << config.status().message();
  const robot::ArmModel arm = can::arm_model_from_config(config.value()).value();
  RobotGeometry geometry(arm, 0.01);
  ASSERT_EQ(geometry.element_count(), 8);  // OpenArm's config: 8 spheres on 7 links
  SplitMix64 rng(7);
  robot::JointVector q{}, seed{};
  double sink = 0.0;
  g_allocations.store(0);
  g_counting.store(true);
  for (int state = 0; state < 1000; ++state) {
    for (int j = 0; j < robot::kArmDof; ++j) q[j] = arm.lower[j] + rng.uniform() * (arm.upper[j] - arm.lower[j]);
    geometry.set_state(robot::arm_forward_kinematics(arm, q), 0.0);
    sink += geometry.element(state % geometry.element_count()).getAABB().min_.z();
    if (state % 20 == 0) {
      for (int j = 0; j < robot::kArmDof; ++j) seed[j] = q[j] + 0.05;
      sink += solve_ik(arm, robot::arm_tcp_pose(arm, q), seed).position_error;
    }
  }
  g_counting.store(false);
  EXPECT_EQ(g_allocations.load(), 0) << "allocations while posing 1000 states and solving 50 IK problems";
  EXPECT_TRUE(std::isfinite(sink));
}

}  // namespace
}  // namespace i2a::safety
