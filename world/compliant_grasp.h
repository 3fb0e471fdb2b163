// The compliant grasp (docs/world.md, rule 2): what the closing pads of the
// Franka Hand do to one object in one step, without a physics engine.
//
// A real parallel gripper is compliant: the first pad to touch an object
// pushes it along the closing axis (and turns a box about the vertical until
// a pair of its faces lies flat on the pads) until both pads touch; the
// coupled fingers then hold it centred between them. The rule works in the
// horizontal plane, on the object's cross-section (every object stands
// upright: it is a prism, the same section at every height):
//
//  - across: the closing axis (hand y, the left pad at +y) projected on the
//    horizontal plane; along: the horizontal axis across it. Coordinates
//    (along, across) are measured from the TCP.
//  - The pads are 22 mm wide (the finger boxes of
//    robot/franka_collision_model.h): an object is in their way when its
//    section meets the strip |along| <= 11 mm, its height range meets the
//    pads' (the fingertip 9.5 mm below the TCP up to 45 mm above it), and
//    the section reaches into the gap between the pads.
//  - A pad touches when it would be more than `touch` inside the section.
//    A hand tilted by up to kMaxHandTilt is allowed: the pad faces are then
//    tilted planes, and a pad's position is taken where it is farthest in
//    over the height the pads share with the object (exact for a prism).
//  - The first touch turns a box about its vertical axis (through its
//    centre) as a parallel-jaw squeeze does (Goldberg, "Orienting polygonal
//    parts without sensors", Algorithmica 1993): towards the nearer minimum
//    of its width between the pads, so that a pair of faces lies flat on
//    them, and pushes the object along `across` so that the pad only
//    touches it. For a box of half sides a (along u) and b, the faces normal
//    to u end on the pads when u is less than atan(b / a) from the closing
//    axis (more than 45 deg for the narrow faces of an oblong box). When both pads touch, the object is centred between
//    them (its centre keeps its `along` offset: flat pads do not slide it
//    sideways) and attached; the opening stops at its width.
//  - Failures (the grasp is refused and recorded, never passed silently):
//    a box within kSqueezeUnstableMargin of its widest orientation between
//    the pads (it could turn either way), pads meeting the object
//    less than kMinOverlap below its top (they close on its top edge, or a
//    finger landed on top of it), a cylinder's axis more than the pads' half
//    width beside their centre line or a box face overlapping the pads by
//    less than kMinOverlap (the push would slide it out of the fingers), a
//    section wider than the opening, a hand tilted more than kMaxHandTilt,
//    and a push of more than kMaxPush in all. (A push into another object or
//    off its support is checked by the world, which knows the other
//    objects: world_sim.cpp.)
//
// Pure geometry: allocation-free, no state.
#pragma once

#include <cstdint>

#include <Eigen/Geometry>

#include "world/scene.h"

namespace i2a::world {

inline constexpr double kPadHalfWidth = 0.011;     // the finger box's half extent along hand x
// A box whose width between the pads is within this angle of its maximum
// (the squeeze's unstable orientation, atan(b / a) from the faces normal to
// u) is refused: which way it turns is left to chance.
inline constexpr double kSqueezeUnstableMargin = 10.0 * 3.14159265358979323846 / 180.0;
inline constexpr double kMaxHandTilt = 15.0 * 3.14159265358979323846 / 180.0;
inline constexpr double kMaxPush = 0.02;           // metres the pads may push an object in one close
inline constexpr double kMinOverlap = 0.005;       // metres of pad on the object's side (height) or face (along)

enum class PadOutcome : uint8_t {
  kNone,    // not in the pads' way, not touched yet, or a finger already inside it (the contact check's)
  kPush,    // pushed (and turned): `pose`
  kAttach,  // both pads touch: `pose` centred and attached
  kFail,    // `failure` with `amount` (radians or metres)
};

enum class PadFailure : uint8_t { kNone, kTurnTooLarge, kOnTop, kBesideThePads, kTooWide, kHandTilted, kPushTooFar };
const char* pad_failure_name(PadFailure f);

struct PadStep {
  PadOutcome outcome = PadOutcome::kNone;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  double width = 0.0;   // kPush, kAttach: the opening at which both pads touch it
  double pushed = 0.0;  // metres moved along `across` in this step
  double turned = 0.0;  // radians turned about the vertical in this step
  PadFailure failure = PadFailure::kNone;
  double amount = 0.0;
};

// The pads closing from `opening` to `next` on `obj`, for the hand frame in
// the world; `pushed_before` is how far this close has pushed it already.
PadStep close_pads(const Object& obj, const Eigen::Isometry3d& hand, double opening, double next, double pushed_before, double touch);

}  // namespace i2a::world
