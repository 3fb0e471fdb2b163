// What the collision check needs to know about an arm's bodies, for the
// Franka (robot/franka_collision_model.h: its capsules, finger boxes and
// MoveIt's allowed pairs) or a serial chain with spheres per link (a CAN
// arm's, robot/arm_model.h):
// - which bodies exist (a chain: link1..link7 that carry spheres; no
//   separate hand or fingers, link7 is the gripper),
// - which pairs may touch (Franka: robot::self_collision_allowed; chain:
//   neighbouring links, |i - j| <= 1, and link5 / link7 across the wrist),
// - which bodies a held object may touch (Franka: link6, link7, hand,
//   fingers; chain: link6, link7),
// - which bodies the table and the workspace walls bound (Franka: links
//   2-7 and the hand group / the hand group; chain: links 2-7 / link7),
// - every body's lever arm about every joint, margin included (the bound
//   the densification rests on, docs/safety.md), and what the held
//   object's lever arms need: the chain distances from each joint's
//   origin to link7's origin and where link7's origin sits in the hand
//   frame.
// For the Franka these are exactly the values the Franka-only check used
// (tests/safety/franka_equivalence_test.cpp proves the verdicts identical).
#pragma once

#include <array>

#include <Eigen/Core>

#include "robot/arm_model.h"
#include "robot/franka_collision_model.h"

namespace i2a::safety {

struct ArmBodies {
  using BodyFlags = std::array<bool, robot::kBodyCount>;
  BodyFlags present{};
  std::array<BodyFlags, robot::kBodyCount> self_collision_allowed{};
  BodyFlags held_contact_allowed{};
  BodyFlags against_table{};
  BodyFlags against_walls{};
  // lever[b][j]: bound on the distance from joint j + 1's origin to any
  // point of body b grown by the margin; 0 when the joint does not move it.
  std::array<std::array<double, robot::kArmDof>, robot::kBodyCount> lever{};
  // to_last_link[j]: bound on the distance from joint j + 1's origin to link7's origin.
  std::array<double, robot::kArmDof> to_last_link{};
  Eigen::Vector3d last_link_in_hand = Eigen::Vector3d::Zero();
};

ArmBodies arm_bodies(const robot::ArmModel& arm, double margin);

// Largest |center| + radius over the spheres of chain link `link` (1..7).
double chain_link_extent(const robot::SerialChain& chain, int link);

// True when the two models put the same volumes on the same kinematics
// (the Panda and the FR3 do: only their limits differ).
bool same_geometry(const robot::ArmModel& a, const robot::ArmModel& b);

}  // namespace i2a::safety
