#include "safety/arm_bodies.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "robot/franka_model.h"

namespace i2a::safety {
namespace {

using robot::Body;
using robot::kArmDof;
using robot::kBodyCount;

double norm3(const std::array<double, 3>& v) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

ArmBodies franka_bodies(double margin) {
  ArmBodies out;
  for (int b = 0; b < kBodyCount; ++b) {
    const Body body = static_cast<Body>(b);
    out.present[b] = true;
    for (int c = 0; c < kBodyCount; ++c) out.self_collision_allowed[b][c] = robot::self_collision_allowed(body, static_cast<Body>(c));
    out.held_contact_allowed[b] = robot::held_object_contact_allowed(body);
    // link0 stands on the table and link1's volume reaches into link0's.
    out.against_table[b] = body > Body::kLink1;
    // The workspace bounds the TCP; the base stands outside it (docs/safety.md).
    out.against_walls[b] = body >= Body::kHand;
    for (int j = 0; j < kArmDof; ++j) out.lever[b][j] = robot::lever_arm(body, j + 1, margin);
  }
  for (int j = 0; j < kArmDof; ++j) {
    double chain = 0.0;
    for (int k = j + 1; k < kArmDof; ++k) chain += std::hypot(robot::kFrankaDh[k].a, robot::kFrankaDh[k].d);
    out.to_last_link[j] = chain;
  }
  // Link7's origin sits kFlangeD behind the hand along its z.
  out.last_link_in_hand = Eigen::Vector3d(0, 0, -robot::kFlangeD);
  return out;
}

ArmBodies chain_bodies(const robot::SerialChain& chain, double margin) {
  ArmBodies out;
  // distance[k]: joint k + 1's origin to joint k + 2's (the joint frames' origins lie on their axes).
  std::array<double, kArmDof> step{};
  for (int k = 0; k < kArmDof; ++k) step[k] = norm3(chain.joints[static_cast<size_t>(k)].origin_xyz);
  for (int link = 1; link <= kArmDof; ++link) {
    const int b = static_cast<int>(Body::kLink0) + link;
    out.present[b] = chain.sphere_count[static_cast<size_t>(link - 1)] > 0;
    out.held_contact_allowed[b] = link >= 6;  // the wrist and the gripper carry it
    out.against_table[b] = link >= 2;
    out.against_walls[b] = link == kArmDof;
    const double extent = chain_link_extent(chain, link);
    for (int j = 1; j <= link; ++j) {
      double distance = 0.0;
      for (int k = j; k < link; ++k) distance += step[k];
      out.lever[b][j - 1] = distance + extent + margin;
    }
  }
  for (int b = 0; b < kBodyCount; ++b) {
    for (int c = 0; c < kBodyCount; ++c) {
      // Only links exist on a chain; neighbours share a joint and touch by
      // construction. Link5 / link7 across the wrist, as on the Franka: in
      // OpenArm's config their spheres come within 0.6 mm of each other
      // (never touching) in half of the joint range, so any margin would
      // refuse half of the wrist's motions (docs/safety.md).
      const bool wrist = std::min(b, c) == static_cast<int>(Body::kLink5) && std::max(b, c) == static_cast<int>(Body::kLink7);
      out.self_collision_allowed[b][c] = !out.present[b] || !out.present[c] || std::abs(b - c) <= 1 || wrist;
    }
  }
  for (int j = 0; j < kArmDof; ++j) {
    double distance = 0.0;
    for (int k = j + 1; k < kArmDof; ++k) distance += step[k];
    out.to_last_link[j] = distance;
  }
  out.last_link_in_hand = Eigen::Vector3d::Zero();  // the chain's hand is link7
  return out;
}

}  // namespace

double chain_link_extent(const robot::SerialChain& chain, int link) {
  double extent = 0.0;
  const size_t i = static_cast<size_t>(link - 1);
  for (size_t s = 0; s < chain.sphere_count[i] && s < robot::kMaxLinkSpheres; ++s) {
    const robot::LinkSphere& sphere = chain.spheres[i][s];
    extent = std::max(extent, norm3(sphere.center) + sphere.radius);
  }
  return extent;
}

ArmBodies arm_bodies(const robot::ArmModel& arm, double margin) {
  return arm.kinematics == robot::ArmKinematics::kSerialChain ? chain_bodies(arm.chain, margin) : franka_bodies(margin);
}

bool same_geometry(const robot::ArmModel& a, const robot::ArmModel& b) {
  if (a.kinematics != b.kinematics) return false;
  if (a.kinematics == robot::ArmKinematics::kFranka) return true;
  // Plain arrays of doubles and sizes: no padding to compare.
  return std::memcmp(&a.chain, &b.chain, sizeof a.chain) == 0;
}

}  // namespace i2a::safety
