// Coarse collision geometry of the Franka arm and hand.
//
// Capsules (segment + radius) per link, from franka_ros's franka_description
// self-collision volumes (robots/common/franka_arm.xacro and franka_hand.xacro,
// `collision_capsule`: a cylinder of `length` between two spheres of the same
// radius, centred at `xyz` along `direction`; link7's volumes sit in a frame
// turned by pi/4 about z, already applied here). The fingers are boxes that
// enclose franka_hand.xacro's five collision boxes of each finger. Radii here
// are the base radii; the check adds its safety margin to every body.
//
// Bodies are posed by body_poses() from the link frames and the gripper
// opening (distance between the finger pads; each finger moves opening/2).
#pragma once

#include <array>
#include <cstdint>

#include <Eigen/Geometry>

#include "robot/franka_kinematics.h"

namespace i2a::robot {

enum class Body : uint8_t {
  kLink0, kLink1, kLink2, kLink3, kLink4, kLink5, kLink6, kLink7,
  kHand, kLeftFinger, kRightFinger,
};
inline constexpr int kBodyCount = 11;

const char* body_name(Body body);  // "link0" ... "link7", "hand", "left_finger", "right_finger"

// How many joints move the body (link_i: i; hand and fingers: 7).
int body_joint_count(Body body);

struct Capsule {
  Body body;
  Eigen::Vector3d a;  // segment ends in the body frame
  Eigen::Vector3d b;
  double radius;
};
inline constexpr int kCapsuleCount = 12;
const std::array<Capsule, kCapsuleCount>& arm_capsules();

// Axis-aligned box in a finger's frame (finger frame = hand * Trans(0, +-opening/2, 0.0584)).
struct FingerBox {
  Body body;
  Eigen::Vector3d center;
  Eigen::Vector3d half_extent;
};
const std::array<FingerBox, 2>& finger_boxes();

using BodyPoses = std::array<Eigen::Isometry3d, kBodyCount>;
BodyPoses body_poses(const LinkFrames& frames, double gripper_opening);

// Bodies whose volumes touch by construction (joint neighbours, the hand on
// link7 and the fingers on the hand and on each other) and are never checked
// against each other for self-collision. Includes link5/link7 and link6/hand,
// which overlap in franka_description's own volumes at the wrist.
bool self_collision_allowed(Body a, Body b);

// Bodies an object held between the fingers may touch: those that carry it
// (link6, link7, the hand and the fingers). The hand's second capsule
// (franka_description's volume for the open fingers' sweep, hand z 0.10)
// intersects every held object by construction. The collision check tests
// a held object against every other body (links 0-5); the simulated world
// does not check it against the robot at all (docs/world.md).
bool held_object_contact_allowed(Body body);

// An upper bound, valid in every configuration, on the distance from the
// origin of joint `joint` (1..7; the origin lies on the joint's axis) to any
// point of `body`'s volumes grown by `margin`: the chain of fixed distances
// between successive joint origins (sqrt(a^2 + d^2) per DH row) plus the
// body's extent from its own frame, at any gripper opening. Zero when the
// joint does not move the body. A point of the body then moves at most
// sum_j lever_arm(body, j) * |dq_j| when the joints move by dq: the bound the
// densification of the collision check rests on (docs/safety.md).
double lever_arm(Body body, int joint, double margin);

}  // namespace i2a::robot
