// JointPath: the joint-space geometry of one chunk, shared by the collision
// check (safety/) and the 1 kHz loop (control/), so the check verifies
// exactly the path the arm follows.
//
// The path q(s) runs through a start state and up to kMaxWaypoints
// waypoints. It is a chain of quintic Hermite segments, one per waypoint,
// with position, first and second derivative shared at every knot, so q(s)
// is C2: a time parameterisation s(t) with continuous s' and s'' gives a
// joint velocity and acceleration without steps. The parameter s is the
// cumulative joint-space chord length (rad) between knots.
//   - The first knot is PathStart: q, dq/ds and d2q/ds2 (all zero for a
//     start at rest). A chunk that replaces a running one starts from the
//     running trajectory's state at the switch point, so the blend is part
//     of the geometry (see control/chunk_transition.h).
//   - Interior knots get the derivatives of the parabola through their two
//     neighbours (a non-uniform Catmull-Rom rule).
//   - The last waypoint gets the last chord's direction (unit length) as
//     its first derivative and zero second derivative, so a single
//     waypoint reached from a start whose dq/ds points at it (the loop's
//     start from rest, control/) is the straight segment at uniform speed
//     in s. The time parameterisation ends the motion at rest there.
//
// Fixed capacity, no allocation: build() fills arrays inside the object;
// only an error message allocates. All queries are const, noexcept and
// safe to call from several threads once built.
#pragma once

#include <array>
#include <span>

#include "common/status.h"
#include "robot/joint_types.h"

namespace i2a::motion {

// Where a path starts: the joint position and its first and second
// derivative with respect to the path parameter s (all zero for a start at
// rest).
struct PathStart {
  robot::JointVector q{}, dq_ds{}, d2q_ds2{};
};

class JointPath {
 public:
  static constexpr int kMaxWaypoints = 64;
  static constexpr double kMinKnotDistance = 1e-9;  // rad, Euclidean in joint space

  // Rejects, with a message naming the waypoint: none, more than
  // kMaxWaypoints, a non-finite value in the start or a waypoint, a knot
  // closer than kMinKnotDistance to the one before it (the caller drops
  // repeated poses; a zero-length segment has no direction). On error the
  // path is empty (length() == 0, waypoint_count() == 0).
  Status build(const PathStart& start, std::span<const robot::JointVector> waypoints);

  double length() const noexcept { return knot_s_[segment_count_]; }  // s runs over [0, length()]
  robot::JointVector position(double s) const noexcept;              // q(s): what the loop commands at s
  robot::JointVector first_derivative(double s) const noexcept;      // dq/ds
  robot::JointVector second_derivative(double s) const noexcept;     // d2q/ds2
  robot::JointVector third_derivative(double s) const noexcept;      // d3q/ds3
  // Upper bounds of |dq_j/ds| over [s0, s1] (clamped to [0, length()]),
  // from the Bernstein coefficients of each segment's derivative: never
  // below the true maximum.
  robot::JointVector derivative_bound(double s0, double s1) const noexcept;
  // The same for |d2q_j/ds2| and |d3q_j/ds3| over [s0, s1] (default: the
  // whole path), and the range [lower, upper] of q_j over [s0, s1].
  robot::JointVector second_derivative_bound(double s0 = 0.0, double s1 = 1e300) const noexcept;
  robot::JointVector third_derivative_bound(double s0 = 0.0, double s1 = 1e300) const noexcept;
  void position_range(double s0, double s1, robot::JointVector* lower, robot::JointVector* upper) const noexcept;

  int waypoint_count() const noexcept { return segment_count_; }
  double waypoint_s(int i) const noexcept { return knot_s_[i + 1]; }  // q(waypoint_s(i)) == waypoints[i]
  const robot::JointVector& waypoint(int i) const noexcept { return knot_q_[i + 1]; }
  const PathStart& start() const noexcept { return start_; }

 private:
  static constexpr int kKnots = kMaxWaypoints + 1;
  // Power-basis coefficients of q_j(u), u = (s - knot_s) / h in [0, 1].
  using Quintic = std::array<double, 6>;

  int segment_at(double s) const noexcept;
  template <int Order>
  robot::JointVector bound(double s0, double s1) const noexcept;

  PathStart start_{};
  int segment_count_ = 0;
  std::array<double, kKnots> knot_s_{};
  std::array<robot::JointVector, kKnots> knot_q_{};
  std::array<std::array<Quintic, robot::kArmDof>, kMaxWaypoints> coefficients_{};
};

}  // namespace i2a::motion
