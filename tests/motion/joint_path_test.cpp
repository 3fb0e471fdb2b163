// JointPath: interpolation through the waypoints, C2 at every knot, the
// start state honoured, derivatives against finite differences, and the
// Bernstein bounds never below the densely sampled maxima. Random waypoints
// come from a seeded SplitMix64; the seed is printed on failure.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "common/splitmix64.h"
#include "motion/joint_path.h"

namespace i2a::motion {
namespace {

using robot::JointVector;
using robot::kArmDof;

double uniform(SplitMix64& rng, double lo, double hi) { return lo + (hi - lo) * rng.uniform(); }

std::vector<JointVector> random_waypoints(SplitMix64& rng, const JointVector& from, int count, double step) {
  std::vector<JointVector> out;
  JointVector q = from;
  for (int i = 0; i < count; ++i) {
    for (double& x : q) x += uniform(rng, -step, step);
    out.push_back(q);
  }
  return out;
}

PathStart random_start(SplitMix64& rng, bool at_rest) {
  PathStart start;
  for (int j = 0; j < kArmDof; ++j) {
    start.q[j] = uniform(rng, -1.0, 1.0);
    if (!at_rest) {
      start.dq_ds[j] = uniform(rng, -0.4, 0.4);
      start.d2q_ds2[j] = uniform(rng, -2.0, 2.0);
    }
  }
  return start;
}

TEST(JointPath, PassesThroughEveryWaypointAndStartsAtTheStart) {
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    SplitMix64 rng(seed);
    const PathStart start = random_start(rng, seed % 2 == 0);
    const auto waypoints = random_waypoints(rng, start.q, 1 + static_cast<int>(seed % 9), 0.3);
    JointPath path;
    ASSERT_TRUE(path.build(start, waypoints).is_ok());
    ASSERT_EQ(path.waypoint_count(), static_cast<int>(waypoints.size()));
    const JointVector q0 = path.position(0.0), dq0 = path.first_derivative(0.0), ddq0 = path.second_derivative(0.0);
    for (int j = 0; j < kArmDof; ++j) {
      EXPECT_NEAR(q0[j], start.q[j], 1e-12);
      EXPECT_NEAR(dq0[j], start.dq_ds[j], 1e-9);
      EXPECT_NEAR(ddq0[j], start.d2q_ds2[j], 1e-7);
    }
    for (int i = 0; i < path.waypoint_count(); ++i) {
      const JointVector q = path.position(path.waypoint_s(i));
      for (int j = 0; j < kArmDof; ++j) EXPECT_NEAR(q[j], waypoints[i][j], 1e-12) << "waypoint " << i;
    }
    const JointVector end_d1 = path.first_derivative(path.length());
    const JointVector end_d2 = path.second_derivative(path.length());
    const int n = path.waypoint_count();
    const JointVector& before = n >= 2 ? waypoints[n - 2] : start.q;
    const double chord = path.length() - (n >= 2 ? path.waypoint_s(n - 2) : 0.0);
    for (int j = 0; j < kArmDof; ++j) {
      EXPECT_NEAR(end_d1[j], (waypoints[n - 1][j] - before[j]) / chord, 1e-9);
      EXPECT_NEAR(end_d2[j], 0.0, 1e-7);
    }
  }
}

TEST(JointPath, IsC2AtEveryKnot) {
  for (uint64_t seed = 100; seed < 120; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    SplitMix64 rng(seed);
    const PathStart start = random_start(rng, false);
    const auto waypoints = random_waypoints(rng, start.q, 8, 0.4);
    JointPath path;
    ASSERT_TRUE(path.build(start, waypoints).is_ok());
    for (int i = 0; i + 1 < path.waypoint_count(); ++i) {
      const double s = path.waypoint_s(i), e = 1e-9;
      const JointVector a1 = path.first_derivative(s - e), b1 = path.first_derivative(s + e);
      const JointVector a2 = path.second_derivative(s - e), b2 = path.second_derivative(s + e);
      for (int j = 0; j < kArmDof; ++j) {
        EXPECT_NEAR(a1[j], b1[j], 1e-6) << "knot " << i << " joint " << j;
        EXPECT_NEAR(a2[j], b2[j], 1e-4) << "knot " << i << " joint " << j;
      }
    }
  }
}

TEST(JointPath, DerivativesMatchFiniteDifferences) {
  SplitMix64 rng(7);
  const PathStart start = random_start(rng, false);
  const auto waypoints = random_waypoints(rng, start.q, 6, 0.3);
  JointPath path;
  ASSERT_TRUE(path.build(start, waypoints).is_ok());
  const double h = 1e-5;
  for (int k = 1; k < 200; ++k) {
    const double s = path.length() * k / 200.0;
    const JointVector qp = path.position(s + h), qm = path.position(s - h);
    const JointVector d1p = path.first_derivative(s + h), d1m = path.first_derivative(s - h);
    const JointVector d2p = path.second_derivative(s + h), d2m = path.second_derivative(s - h);
    const JointVector d1 = path.first_derivative(s), d2 = path.second_derivative(s), d3 = path.third_derivative(s);
    for (int j = 0; j < kArmDof; ++j) {
      EXPECT_NEAR((qp[j] - qm[j]) / (2 * h), d1[j], 1e-6 * (1 + std::abs(d1[j])));
      EXPECT_NEAR((d1p[j] - d1m[j]) / (2 * h), d2[j], 1e-4 * (1 + std::abs(d2[j])));
      // The third derivative jumps at knots; skip samples straddling one.
      bool near_knot = false;
      for (int i = 0; i < path.waypoint_count(); ++i) near_knot |= std::abs(s - path.waypoint_s(i)) < 2 * h;
      if (!near_knot) {
        EXPECT_NEAR((d2p[j] - d2m[j]) / (2 * h), d3[j], 1e-2 * (1 + std::abs(d3[j])));
      }
    }
  }
}

TEST(JointPath, BoundsAreNeverBelowTheSampledMaxima) {
  for (uint64_t seed = 200; seed < 215; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    SplitMix64 rng(seed);
    const PathStart start = random_start(rng, seed % 3 == 0);
    const auto waypoints = random_waypoints(rng, start.q, 1 + static_cast<int>(seed % 7), 0.5);
    JointPath path;
    ASSERT_TRUE(path.build(start, waypoints).is_ok());
    const double s0 = path.length() * 0.13, s1 = path.length() * 0.77;
    const JointVector bound = path.derivative_bound(s0, s1);
    const JointVector bound2 = path.second_derivative_bound(), bound3 = path.third_derivative_bound();
    JointVector lower, upper;
    path.position_range(s0, s1, &lower, &upper);
    for (int k = 0; k <= 2000; ++k) {
      const double s = s0 + (s1 - s0) * k / 2000.0;
      const double t = path.length() * k / 2000.0;
      const JointVector d1 = path.first_derivative(s), q = path.position(s);
      const JointVector d2 = path.second_derivative(t), d3 = path.third_derivative(t);
      for (int j = 0; j < kArmDof; ++j) {
        ASSERT_LE(std::abs(d1[j]), bound[j] + 1e-12);
        ASSERT_LE(std::abs(d2[j]), bound2[j] + 1e-9);
        ASSERT_LE(std::abs(d3[j]), bound3[j] + 1e-6);
        ASSERT_GE(q[j], lower[j] - 1e-12);
        ASSERT_LE(q[j], upper[j] + 1e-12);
      }
    }
  }
}

TEST(JointPath, SingleKeyposeFromRestIsAStraightLine) {
  PathStart start;
  start.q = {0.0, -0.5, 0.0, -2.0, 0.0, 1.5, 0.7};
  const JointVector goal = {0.3, -0.2, 0.1, -1.8, 0.2, 1.7, 0.5};
  // Started towards the goal with unit dq/ds, as the loop starts from rest:
  // the path is the segment at uniform speed in s.
  double norm = 0.0;
  for (int j = 0; j < kArmDof; ++j) norm += (goal[j] - start.q[j]) * (goal[j] - start.q[j]);
  norm = std::sqrt(norm);
  for (int j = 0; j < kArmDof; ++j) start.dq_ds[j] = (goal[j] - start.q[j]) / norm;
  JointPath path;
  ASSERT_TRUE(path.build(start, std::span<const JointVector>(&goal, 1)).is_ok());
  for (int k = 0; k <= 100; ++k) {
    const JointVector q = path.position(path.length() * k / 100.0);
    const double f = (q[0] - start.q[0]) / (goal[0] - start.q[0]);
    EXPECT_NEAR(f, k / 100.0, 1e-12);
    for (int j = 0; j < kArmDof; ++j) EXPECT_NEAR(q[j], start.q[j] + f * (goal[j] - start.q[j]), 1e-12);
  }
}

TEST(JointPath, RejectsBadInputWithANamedError) {
  JointPath path;
  PathStart start;
  EXPECT_NE(path.build(start, {}).message().find("no waypoint"), std::string::npos);
  std::vector<JointVector> many(65, JointVector{1.0});
  EXPECT_NE(path.build(start, many).message().find("at most 64"), std::string::npos);
  std::vector<JointVector> nan_point = {JointVector{0.1}, JointVector{std::nan("")}};
  EXPECT_NE(path.build(start, nan_point).message().find("waypoint 1 has a non-finite"), std::string::npos);
  std::vector<JointVector> repeat = {JointVector{0.1}, JointVector{0.1}};
  EXPECT_NE(path.build(start, repeat).message().find("waypoint 1 repeats"), std::string::npos);
  EXPECT_EQ(path.waypoint_count(), 0);
  EXPECT_EQ(path.length(), 0.0);
  start.dq_ds[3] = INFINITY;
  EXPECT_NE(path.build(start, nan_point).message().find("start state"), std::string::npos);
}

}  // namespace
}  // namespace i2a::motion
