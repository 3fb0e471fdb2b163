#include "robot/franka_collision_model.h"

#include <algorithm>
#include <cmath>

#include "robot/franka_model.h"

namespace i2a::robot {
namespace {

using V = Eigen::Vector3d;

// A franka_description capsule: centre, unit direction, cylinder length.
Capsule make_capsule(Body body, V centre, V direction, double length, double radius) {
  return Capsule{body, centre - 0.5 * length * direction, centre + 0.5 * length * direction, radius};
}

std::array<Capsule, kCapsuleCount> build_capsules() {
  const V x = V::UnitX(), y = V::UnitY(), z = V::UnitZ();
  // link7's volumes are given in link7_sc = link7 * Rot_z(pi/4).
  const Eigen::Matrix3d sc7 = Eigen::AngleAxisd(kPi / 4, z).toRotationMatrix();
  return {{
      make_capsule(Body::kLink0, V(-0.075, 0, 0.06), x, 0.03, 0.06),
      make_capsule(Body::kLink1, V(0, 0, -0.1915), z, 0.283, 0.06),
      make_capsule(Body::kLink2, V(0, 0, 0), z, 0.12, 0.06),
      make_capsule(Body::kLink3, V(0, 0, -0.145), z, 0.15, 0.06),
      make_capsule(Body::kLink4, V(0, 0, 0), z, 0.12, 0.06),
      make_capsule(Body::kLink5, V(0, 0, -0.26), z, 0.10, 0.06),
      make_capsule(Body::kLink5, V(0, 0.08, -0.13), z, 0.14, 0.025),
      make_capsule(Body::kLink6, V(0, 0, -0.03), z, 0.08, 0.05),
      make_capsule(Body::kLink7, sc7 * V(0, 0, 0.01), sc7 * z, 0.14, 0.04),
      make_capsule(Body::kLink7, sc7 * V(0.06, 0, 0.082), sc7 * x, 0.01, 0.03),
      make_capsule(Body::kHand, V(0, 0, 0.04), y, 0.1, 0.04),
      make_capsule(Body::kHand, V(0, 0, 0.10), y, 0.1, 0.02),
  }};
}

// Bounding box of each finger's five collision boxes in franka_hand.xacro
// (x +-0.011, y 0..0.026 outward from the pad, z 0..0.0545 from the finger joint).
std::array<FingerBox, 2> build_finger_boxes() {
  return {{
      {Body::kLeftFinger, V(0, 0.013, 0.02725), V(0.011, 0.013, 0.02725)},
      {Body::kRightFinger, V(0, -0.013, 0.02725), V(0.011, 0.013, 0.02725)},
  }};
}

}  // namespace

const char* body_name(Body body) {
  static constexpr const char* kNames[kBodyCount] = {
      "link0", "link1", "link2", "link3", "link4", "link5", "link6", "link7",
      "hand", "left_finger", "right_finger"};
  return kNames[static_cast<int>(body)];
}

int body_joint_count(Body body) {
  const int index = static_cast<int>(body);
  return index <= static_cast<int>(Body::kLink7) ? index : kArmDof;
}

const std::array<Capsule, kCapsuleCount>& arm_capsules() {
  static const std::array<Capsule, kCapsuleCount> capsules = build_capsules();
  return capsules;
}

const std::array<FingerBox, 2>& finger_boxes() {
  static const std::array<FingerBox, 2> boxes = build_finger_boxes();
  return boxes;
}

BodyPoses body_poses(const LinkFrames& frames, double gripper_opening) {
  BodyPoses poses;
  for (int i = 0; i <= kArmDof; ++i) poses[i] = frames.link[i];
  const double half = 0.5 * std::clamp(gripper_opening, 0.0, kMaxGripperOpening);
  poses[static_cast<int>(Body::kHand)] = frames.hand;
  poses[static_cast<int>(Body::kLeftFinger)] = frames.hand * Eigen::Translation3d(0.0, half, kFingerJointZ);
  poses[static_cast<int>(Body::kRightFinger)] = frames.hand * Eigen::Translation3d(0.0, -half, kFingerJointZ);
  return poses;
}

bool self_collision_allowed(Body a, Body b) {
  int i = static_cast<int>(a), j = static_cast<int>(b);
  if (i > j) std::swap(i, j);
  if (i == j) return true;
  const int hand = static_cast<int>(Body::kHand);
  // The wrist, the hand and the fingers move as one.
  if (j >= hand) return i >= static_cast<int>(Body::kLink6);
  // Arm pairs MoveIt's Panda SRDF (panda_moveit_config) disables as
  // "Adjacent" or "Never" (cannot touch within the joint limits), plus
  // link5/link7, whose franka_description volumes overlap at the wrist.
  static constexpr bool kAllowed[8][8] = {
      //        0  1  2  3  4  5  6  7
      /* 0 */ {1, 1, 1, 1, 1, 0, 0, 0},
      /* 1 */ {1, 1, 1, 1, 1, 0, 0, 0},
      /* 2 */ {1, 1, 1, 1, 1, 0, 1, 0},
      /* 3 */ {1, 1, 1, 1, 1, 1, 1, 1},
      /* 4 */ {1, 1, 1, 1, 1, 1, 1, 1},
      /* 5 */ {0, 0, 0, 1, 1, 1, 1, 1},
      /* 6 */ {0, 0, 1, 1, 1, 1, 1, 1},
      /* 7 */ {0, 0, 0, 1, 1, 1, 1, 1},
  };
  return kAllowed[i][j];
}

bool held_object_contact_allowed(Body body) { return body >= Body::kLink6; }

namespace {

// Largest distance from the body frame's origin to a point of its volumes;
// for the hand and the fingers measured from link7's origin, at both ends of
// the opening range (the distance to a box corner is convex in the opening).
double body_extent(Body body) {
  const int index = static_cast<int>(body);
  Eigen::Isometry3d in_frame = Eigen::Isometry3d::Identity();
  const LinkFrames home = forward_kinematics(JointVector{});
  double reach = 0.0;
  for (double opening : {0.0, kMaxGripperOpening}) {
    const BodyPoses poses = body_poses(home, opening);
    // Express the body in its reference frame: its own for links, link7's for the rest.
    in_frame = index <= static_cast<int>(Body::kLink7)
                   ? Eigen::Isometry3d::Identity()
                   : home.link[kArmDof].inverse() * poses[index];
    for (const Capsule& c : arm_capsules()) {
      if (c.body != body) continue;
      reach = std::max(reach, (in_frame * c.a).norm() + c.radius);
      reach = std::max(reach, (in_frame * c.b).norm() + c.radius);
    }
    for (const FingerBox& box : finger_boxes()) {
      if (box.body != body) continue;
      for (int corner = 0; corner < 8; ++corner) {
        const Eigen::Vector3d sign((corner & 1) ? 1.0 : -1.0, (corner & 2) ? 1.0 : -1.0,
                                   (corner & 4) ? 1.0 : -1.0);
        const Eigen::Vector3d p = box.center + sign.cwiseProduct(box.half_extent);
        // The box is convex: its farthest point from any origin is a corner.
        reach = std::max(reach, (in_frame * p).norm());
      }
    }
  }
  return reach;
}

}  // namespace

double lever_arm(Body body, int joint, double margin) {
  const int moved_by = body_joint_count(body);
  if (joint < 1 || joint > moved_by) return 0.0;
  // Distance from joint origin `joint` to the origin of frame `moved_by`.
  double chain = 0.0;
  for (int k = joint; k < moved_by; ++k) {
    const DhRow& row = kFrankaDh[k];
    chain += std::hypot(row.a, row.d);
  }
  static const std::array<double, kBodyCount> extents = [] {
    std::array<double, kBodyCount> e{};
    for (int b = 0; b < kBodyCount; ++b) e[b] = body_extent(static_cast<Body>(b));
    return e;
  }();
  return chain + extents[static_cast<int>(body)] + margin;
}

}  // namespace i2a::robot
