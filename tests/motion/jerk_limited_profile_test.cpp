// JerkLimitedProfile: ends exactly at the length at rest, stays inside
// V / A / J (v0 above V allowed to fall), s, v and a continuous (against
// finite differences of the samples), start states honoured, stops from any
// point never overshoot, and bad input is named.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "common/splitmix64.h"
#include "motion/jerk_limited_profile.h"

namespace i2a::motion {
namespace {

void expect_valid(const JerkLimitedProfile& p, double v_top) {
  const ProfileLimits& lim = p.limits();
  const double t0 = p.start_time(), t1 = p.end_time();
  const int n = 4000;
  const double dt = (t1 - t0) / n;
  ProfileSample prev = p.at(t0);
  for (int k = 1; k <= n + 10; ++k) {
    const double t = t0 + k * dt;
    const ProfileSample x = p.at(t);
    ASSERT_LE(x.v, v_top * (1 + 1e-9) + 1e-12) << "t " << t;
    ASSERT_GE(x.v, 0.0);
    ASSERT_LE(std::abs(x.a), lim.acceleration * (1 + 1e-9)) << "t " << t;
    ASSERT_LE(std::abs(x.j), lim.jerk * (1 + 1e-9));
    ASSERT_GE(x.s, prev.s - 1e-12) << "s goes back at t " << t;
    // Continuity: the change over one step is what the derivative allows.
    // Trapezoid rule on v: exact up to J dt^3 / 12.
    ASSERT_NEAR(x.s - prev.s, 0.5 * (x.v + prev.v) * dt, lim.jerk * dt * dt * dt / 12 * (1 + 1e-6) + 1e-12) << "t " << t;
    ASSERT_NEAR(x.v - prev.v, 0.5 * (x.a + prev.a) * dt, lim.jerk * dt * dt + 1e-9) << "t " << t;
    ASSERT_LE(std::abs(x.a - prev.a), lim.jerk * dt * (1 + 1e-9) + 1e-12) << "t " << t;
    prev = x;
  }
  const ProfileSample end = p.at(t1 + 1.0);
  EXPECT_EQ(end.v, 0.0);
  EXPECT_EQ(end.a, 0.0);
}

TEST(JerkLimitedProfile, RestToRestCoversTheLengthInsideTheLimits) {
  SplitMix64 rng(11);
  for (int trial = 0; trial < 200; ++trial) {
    SCOPED_TRACE("trial " + std::to_string(trial));
    const double length = 1e-4 + 3.0 * rng.uniform();
    const ProfileLimits lim{0.1 + 3 * rng.uniform(), 0.5 + 20 * rng.uniform(), 10 + 5000 * rng.uniform()};
    JerkLimitedProfile p;
    ASSERT_TRUE(p.plan(length, 0.0, 0.0, lim).is_ok());
    EXPECT_DOUBLE_EQ(p.at(p.end_time()).s, length);
    EXPECT_NEAR(p.at(p.end_time() - 1e-12).s, length, 1e-9);
    expect_valid(p, lim.velocity);
  }
}

TEST(JerkLimitedProfile, StartsFromAMovingStateAndKeepsIt) {
  SplitMix64 rng(12);
  int planned = 0;
  for (int trial = 0; trial < 300; ++trial) {
    SCOPED_TRACE("trial " + std::to_string(trial));
    const ProfileLimits lim{0.5 + 2 * rng.uniform(), 1 + 10 * rng.uniform(), 50 + 2000 * rng.uniform()};
    const double v0 = 1.5 * lim.velocity * rng.uniform();
    const double a0 = lim.acceleration * (2 * rng.uniform() - 1);
    const double length = 0.05 + 4.0 * rng.uniform();
    JerkLimitedProfile p;
    const Status status = p.plan(length, v0, a0, lim);
    if (!status.is_ok()) {
      const bool known = status.message().find("too short") != std::string::npos ||
                         status.message().find("without reversing") != std::string::npos;
      EXPECT_TRUE(known) << status.message();
      continue;
    }
    ++planned;
    const ProfileSample x0 = p.at(0.0);
    EXPECT_EQ(x0.v, v0);
    EXPECT_EQ(x0.a, a0);
    EXPECT_DOUBLE_EQ(p.at(p.end_time()).s, length);
    expect_valid(p, std::max({lim.velocity, v0, v0 + 0.5 * a0 * std::abs(a0) / lim.jerk}));
  }
  EXPECT_GT(planned, 200);
}

TEST(JerkLimitedProfile, AFastStartOnAShortPathSettlesBelowTheSpeedLimit) {
  // From 2 with V = 0.5: settling at V and stopping needs 2.15, slowing
  // straight to rest 2.1; a length in between settles lower than V.
  const ProfileLimits lim{0.5, 1.0, 10.0};
  JerkLimitedProfile p;
  const Status st = p.plan(2.12, 2.0, 0.0, lim);
  ASSERT_TRUE(st.is_ok()) << st.message();
  EXPECT_DOUBLE_EQ(p.at(p.end_time()).s, 2.12);
  expect_valid(p, 2.0);
  EXPECT_LT(p.at(p.end_time() * 0.9).v, 0.5);
  EXPECT_NE(p.plan(2.05, 2.0, 0.0, lim).message().find("too short"), std::string::npos);
}

TEST(JerkLimitedProfile, StopsFromAnyPointWithoutOvershoot) {
  SplitMix64 rng(13);
  for (int trial = 0; trial < 100; ++trial) {
    SCOPED_TRACE("trial " + std::to_string(trial));
    const ProfileLimits lim{0.2 + 2 * rng.uniform(), 1 + 10 * rng.uniform(), 50 + 2000 * rng.uniform()};
    JerkLimitedProfile p;
    ASSERT_TRUE(p.plan(0.1 + 2 * rng.uniform(), 0.0, 0.0, lim).is_ok());
    const double t = p.end_time() * rng.uniform();
    const JerkLimitedProfile stop = p.stopping_from(t);
    const ProfileSample before = p.at(t), after = stop.at(t);
    EXPECT_NEAR(before.s, after.s, 1e-12);
    EXPECT_NEAR(before.v, after.v, 1e-12);
    EXPECT_NEAR(before.a, after.a, 1e-12);
    EXPECT_LE(stop.end_time(), p.end_time() + 1e-9);
    EXPECT_LE(stop.at(stop.end_time()).s, p.length());
    expect_valid(stop, lim.velocity);
  }
}

TEST(JerkLimitedProfile, SpeedChangeDistanceMatchesTheSamples) {
  JerkLimitedProfile p;
  const ProfileLimits lim{1.0, 2.0, 10.0};
  ASSERT_TRUE(p.plan(100.0, 0.0, 0.0, lim).is_ok());
  // Accelerating to V takes V/A + A/J and covers V/2 of that.
  const double t = speed_change_duration(0.0, 1.0, 2.0, 10.0);
  EXPECT_NEAR(t, 0.5 + 0.2, 1e-12);
  EXPECT_NEAR(p.at(t).v, 1.0, 1e-12);
  EXPECT_NEAR(p.at(t).s, speed_change_distance(0.0, 1.0, 2.0, 10.0), 1e-12);
}

TEST(JerkLimitedProfile, RejectsBadInput) {
  JerkLimitedProfile p;
  EXPECT_NE(p.plan(NAN, 0, 0, {1, 1, 1}).message().find("finite length"), std::string::npos);
  EXPECT_NE(p.plan(1, -1, 0, {1, 1, 1}).message().find("speed >= 0"), std::string::npos);
  EXPECT_NE(p.plan(1, 0, 0, {0, 1, 1}).message().find("limits must be finite and positive"), std::string::npos);
  EXPECT_NE(p.plan(1e-3, 2.0, 0, {2, 1, 10}).message().find("too short"), std::string::npos);
  EXPECT_EQ(p.phase_count(), 0);
}

}  // namespace
}  // namespace i2a::motion
