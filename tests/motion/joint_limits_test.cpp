// The limit tables (the numbers, less libfranka's margins), the FR3
// position-dependent velocity bounds, and the rate limiter: a command
// inside the limits passes unchanged, one outside is brought inside.
#include <gtest/gtest.h>

#include <cmath>

#include "motion/joint_limits.h"
#include "motion/rate_limit.h"
#include "robot/franka_model.h"

namespace i2a::motion {
namespace {

using robot::JointVector;
using robot::RobotModel;

TEST(JointLimits, PandaMatchesLibfranka092) {
  const DerivativeLimits& lim = derivative_limits(robot::panda_arm());
  const JointVector acc = {15, 7.5, 10, 12.5, 15, 20, 20};
  const JointVector jerk = {7500, 3750, 5000, 6250, 7500, 10000, 10000};
  const VelocityBounds v = velocity_bounds(robot::panda_arm(), robot::kReadyPose);
  for (int j = 0; j < 7; ++j) {
    EXPECT_DOUBLE_EQ(lim.acceleration[j], acc[j] - 1e-3);
    EXPECT_DOUBLE_EQ(lim.jerk[j], jerk[j] - 1e-3);
    const double nominal = j < 4 ? 2.175 : 2.61;
    EXPECT_DOUBLE_EQ(v.upper[j], nominal - 1e-3 - 3e-3 * acc[j]);
    EXPECT_DOUBLE_EQ(v.lower[j], -v.upper[j]);
  }
}

TEST(JointLimits, Fr3VelocityDependsOnPosition) {
  const DerivativeLimits& lim = derivative_limits(robot::fr3_arm());
  for (int j = 0; j < 7; ++j) {
    EXPECT_DOUBLE_EQ(lim.acceleration[j], 10 - 1e-3);
    EXPECT_DOUBLE_EQ(lim.jerk[j], 5000 - 1e-3);
  }
  // Mid-range: capped; joint 1 at q = 0: min(2.62, sqrt(12 * 2.7501) - 0.3) = 2.62.
  JointVector q{};
  q[3] = -1.5;
  q[5] = 1.5;
  VelocityBounds v = velocity_bounds(robot::fr3_arm(), q);
  EXPECT_DOUBLE_EQ(v.upper[0], 2.62 - 1e-3);
  EXPECT_DOUBLE_EQ(v.lower[0], -2.62 + 1e-3);
  // Joint 4 approaching its upper stop -0.1458: sqrt(8 * 0.1) - 0.3.
  q[3] = -0.2458;
  v = velocity_bounds(robot::fr3_arm(), q);
  EXPECT_NEAR(v.upper[3], std::sqrt(8.0 * 0.1) - 0.3 - 1e-3, 1e-12);
  EXPECT_DOUBLE_EQ(v.lower[3], -2.62 + 1e-3);
  // Joint 6 near its lower stop 0.54092: the lower bound shrinks.
  q[5] = 0.6;
  v = velocity_bounds(robot::fr3_arm(), q);
  EXPECT_NEAR(v.lower[5], -(std::sqrt(11.0 * (0.6 - 0.54092)) - 0.35) + 1e-3, 1e-12);
  // Beyond a stop nothing may move towards it.
  q[3] = 0.0;
  v = velocity_bounds(robot::fr3_arm(), q);
  EXPECT_LT(v.upper[3], 0.0);
  // The box limit takes the worst corner.
  JointVector lo{}, hi{};
  lo[3] = -1.0;
  hi[3] = -0.2458;
  lo[5] = 0.6;
  hi[5] = 2.0;
  const JointVector box = velocity_limit_over(robot::fr3_arm(), lo, hi);
  EXPECT_NEAR(box[3], std::sqrt(8.0 * 0.1) - 0.3 - 1e-3, 1e-12);
  EXPECT_NEAR(box[5], std::sqrt(11.0 * (0.6 - 0.54092)) - 0.35 - 1e-3, 1e-12);
}

TEST(RateLimit, PassesACommandInsideTheLimitsUnchanged) {
  CommandHistory last;
  last.q = robot::kReadyPose;
  last.dq = {0.5, -0.2, 0.1, 0.3, 0, 0, 0.4};
  last.ddq = {1, 0, 0, -1, 0, 0, 2};
  JointVector commanded;
  for (int j = 0; j < 7; ++j) commanded[j] = last.q[j] + (last.dq[j] + last.ddq[j] * 1e-3) * 1e-3;
  const JointVector out = limit_rate(robot::panda_arm(), commanded, last);
  for (int j = 0; j < 7; ++j) EXPECT_NEAR(out[j], commanded[j], 1e-15);
}

TEST(RateLimit, BringsAStepInsideTheLimits) {
  for (const robot::ArmModel& model : {robot::panda_arm(), robot::fr3_arm()}) {
    CommandHistory history;
    history.q = robot::kReadyPose;
    JointVector target = robot::kReadyPose;
    target[0] += 0.5;  // a step the controller would refuse
    const DerivativeLimits& lim = derivative_limits(model);
    for (int k = 0; k < 2000; ++k) {
      const JointVector sent = limit_rate(model, target, history);
      const CommandHistory next = next_history(sent, history);
      const VelocityBounds v = velocity_bounds(model, history.q);
      for (int j = 0; j < 7; ++j) {
        ASSERT_LE(next.dq[j], v.upper[j] + 1e-9) << "tick " << k;
        ASSERT_GE(next.dq[j], v.lower[j] - 1e-9) << "tick " << k;
        ASSERT_LE(std::abs(next.ddq[j]), lim.acceleration[j] + 1e-6) << "tick " << k;
        ASSERT_LE(std::abs(next.ddq[j] - history.ddq[j]) / 1e-3, lim.jerk[j] + 1e-3) << "tick " << k;
      }
      history = next;
    }
    EXPECT_GT(history.q[0], robot::kReadyPose[0] + 0.1);  // it did move towards the target
  }
}

TEST(RateLimit, ANonFiniteCommandKeepsTheLastPosition) {
  CommandHistory last;
  last.q = robot::kReadyPose;
  JointVector commanded = robot::kReadyPose;
  commanded[2] = NAN;
  const JointVector out = limit_rate(robot::panda_arm(), commanded, last);
  EXPECT_EQ(out[2], last.q[2]);
}

}  // namespace
}  // namespace i2a::motion
