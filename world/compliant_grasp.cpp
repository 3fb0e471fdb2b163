#include "world/compliant_grasp.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include "robot/franka_collision_model.h"
#include "robot/franka_model.h"

namespace i2a::world {
namespace {

using V = Eigen::Vector3d;
using V2 = Eigen::Vector2d;

// A convex polygon of at most 8 vertices: a rectangle clipped by two lines.
struct Polygon {
  std::array<V2, 8> p{};
  int n = 0;
};

// Keeps the part with sign * x <= limit (Sutherland-Hodgman, one edge).
Polygon clip(const Polygon& in, double sign, double limit) {
  Polygon out;
  for (int i = 0; i < in.n; ++i) {
    const V2& a = in.p[static_cast<size_t>(i)];
    const V2& b = in.p[static_cast<size_t>((i + 1) % in.n)];
    const double da = sign * a.x() - limit, db = sign * b.x() - limit;
    if (da <= 0.0) out.p[static_cast<size_t>(out.n++)] = a;
    if ((da < 0.0 && db > 0.0) || (da > 0.0 && db < 0.0)) out.p[static_cast<size_t>(out.n++)] = a + (b - a) * (da / (da - db));
  }
  return out;
}

struct Range {
  double lo = 0.0, hi = 0.0;
  bool empty = true;
};

// The cross-section's extent along `across` within the pads' strip
// |along| <= kPadHalfWidth. `centre` is (along, across) of the object's axis.
Range section_in_strip(const Object& obj, const V2& centre, const V2& u, const V2& v) {
  Range r;
  if (obj.shape.kind == ShapeKind::kBox) {
    Polygon box;
    box.n = 4;
    box.p[0] = centre + obj.shape.a * u + obj.shape.b * v;
    box.p[1] = centre - obj.shape.a * u + obj.shape.b * v;
    box.p[2] = centre - obj.shape.a * u - obj.shape.b * v;
    box.p[3] = centre + obj.shape.a * u - obj.shape.b * v;
    const Polygon strip = clip(clip(box, 1.0, kPadHalfWidth), -1.0, kPadHalfWidth);
    if (strip.n == 0) return r;
    r.lo = r.hi = strip.p[0].y();
    for (int i = 1; i < strip.n; ++i) {
      r.lo = std::min(r.lo, strip.p[static_cast<size_t>(i)].y());
      r.hi = std::max(r.hi, strip.p[static_cast<size_t>(i)].y());
    }
    r.empty = false;
    return r;
  }
  // Cylinders, and cups by their outer wall: a disc.
  const double radius = obj.shape.a;
  const double beside = std::max(0.0, std::abs(centre.x()) - kPadHalfWidth);
  if (beside >= radius) return r;
  const double half_chord = std::sqrt(radius * radius - beside * beside);
  r.lo = centre.y() - half_chord;
  r.hi = centre.y() + half_chord;
  r.empty = false;
  return r;
}

// Reduces an angle to (-pi/2, pi/2].
double half_turn(double a) {
  a = std::remainder(a, std::numbers::pi);
  return a <= -0.5 * std::numbers::pi ? a + std::numbers::pi : a;
}

PadStep fail(PadFailure f, double amount) {
  PadStep s;
  s.outcome = PadOutcome::kFail;
  s.failure = f;
  s.amount = amount;
  return s;
}

}  // namespace

const char* pad_failure_name(PadFailure f) {
  switch (f) {
    case PadFailure::kNone: return "none";
    case PadFailure::kTurnTooLarge: return "turned too far from the pads";
    case PadFailure::kOnTop: return "pads on its top edge";
    case PadFailure::kBesideThePads: return "beside the pads";
    case PadFailure::kTooWide: return "too wide for the opening";
    case PadFailure::kHandTilted: return "hand tilted";
    case PadFailure::kPushTooFar: return "pushed too far";
  }
  return "?";
}

PadStep close_pads(const Object& obj, const Eigen::Isometry3d& hand, double opening, double next, double pushed_before, double contact_tolerance) {
  PadStep none;
  // Only an upright object is a prism for the pads (nothing here tips it;
  // an object released from a tilted hand keeps its tilt).
  if (obj.pose.linear()(2, 2) < std::cos(1.0 * std::numbers::pi / 180.0)) return none;
  const V closing = hand.linear().col(1);
  const V flat(closing.x(), closing.y(), 0.0);
  if (flat.norm() < 0.5) return none;  // the closing axis is nearer vertical than horizontal
  const V across = flat.normalized();
  const V along(across.y(), -across.x(), 0.0);  // along x across = world z
  const double cos_tilt = flat.norm(), sin_tilt = closing.z();

  // Heights: the pads' (the finger boxes' span along hand z) and the object's.
  const robot::FingerBox& finger = robot::finger_boxes()[0];
  const double pad_near = robot::kFingerJointZ + finger.center.z() - finger.half_extent.z();
  const double pad_tip = robot::kFingerJointZ + finger.center.z() + finger.half_extent.z();
  const double za = (hand * V(0.0, 0.0, pad_near)).z(), zb = (hand * V(0.0, 0.0, pad_tip)).z();
  const double bottom = obj.pose.translation().z(), top = bottom + obj.shape.h;
  const double low = std::max(bottom, std::min(za, zb)), high = std::min(top, std::max(za, zb));
  if (high <= low) return none;  // the pads pass above or below it

  // The section in (along, across) from the TCP.
  const V tcp = hand * V(0.0, 0.0, robot::kTcpOffset);
  const V offset = obj.pose.translation() - tcp;
  const V2 centre(offset.dot(along), offset.dot(across));
  const V u3 = obj.pose.linear().col(0), v3 = obj.pose.linear().col(1);
  const V2 u(u3.dot(along), u3.dot(across)), v(v3.dot(along), v3.dot(across));
  const Range section = section_in_strip(obj, centre, u, v);
  if (section.empty) return none;

  // A pad's face is the plane (p - tcp) . closing = +-opening/2; over the
  // shared heights it is farthest in at one end (a prism's section is the
  // same at every height).
  const double d0 = (low - tcp.z()) * sin_tilt, d1 = (high - tcp.z()) * sin_tilt;
  const double in_left = std::max(d0, d1), in_right = std::min(d0, d1);
  auto left_at = [&](double o) { return (0.5 * o - in_left) / cos_tilt; };
  auto right_at = [&](double o) { return (-0.5 * o - in_right) / cos_tilt; };

  if (section.lo >= left_at(opening) || section.hi <= right_at(opening)) return none;  // outside the fingers
  const double touch = 0.5 * contact_tolerance;
  const bool left_reaches = section.hi > left_at(next) + touch, right_reaches = section.lo < right_at(next) - touch;
  if (!left_reaches && !right_reaches) return none;  // between the fingers, not touched yet
  if (high - low < kMinOverlap) return fail(PadFailure::kOnTop, high - low);
  // A finger already inside it came down on it: the contact check's failure.
  if (section.hi > left_at(opening) + contact_tolerance || section.lo < right_at(opening) - contact_tolerance) return none;
  const double hand_tilt = std::acos(std::clamp(-hand.linear()(2, 2), -1.0, 1.0));
  if (hand_tilt > kMaxHandTilt) return fail(PadFailure::kHandTilted, hand_tilt);

  // The faces that meet the pads, the turn that lays them flat, the width
  // between the pads and the length of the face along them.
  double width = 2.0 * obj.shape.a, turn = 0.0;
  if (obj.shape.kind == ShapeKind::kBox) {
    // Turning by `turn` about z makes u (or v) parallel to `across`. The
    // squeeze (Goldberg 1993) turns the box towards the nearer minimum of
    // its width between the pads, w(phi) = 2 (a |cos phi| + b |sin phi|)
    // for u at phi from `across`: the pads end on the faces normal to u
    // when |phi| < atan(b / a), on those normal to v otherwise. Near that
    // maximum of the width it could turn either way: refused.
    const double to_u = half_turn(0.5 * std::numbers::pi - std::atan2(u.y(), u.x()));
    const double unstable = std::atan2(obj.shape.b, obj.shape.a);
    if (std::abs(std::abs(to_u) - unstable) < kSqueezeUnstableMargin) return fail(PadFailure::kTurnTooLarge, std::abs(to_u));
    const bool u_faces = std::abs(to_u) < unstable;
    turn = u_faces ? to_u : half_turn(to_u - 0.5 * std::numbers::pi);
    width = 2.0 * (u_faces ? obj.shape.a : obj.shape.b);
    const double face = 2.0 * (u_faces ? obj.shape.b : obj.shape.a);
    const double on_pad = std::min(kPadHalfWidth, centre.x() + 0.5 * face) - std::max(-kPadHalfWidth, centre.x() - 0.5 * face);
    if (on_pad < kMinOverlap) return fail(PadFailure::kBesideThePads, on_pad);
  } else if (std::abs(centre.x()) > kPadHalfWidth) {
    return fail(PadFailure::kBesideThePads, std::abs(centre.x()));
  }
  if (width > left_at(opening) - right_at(opening) + touch) return fail(PadFailure::kTooWide, width);

  // Push the (turned) section into the gap; both pads touching: centre it.
  PadStep s;
  const double gap = left_at(next) - right_at(next);
  s.width = width * cos_tilt + (in_left - in_right);  // the opening at which both pads touch
  double new_centre = 0.0;
  if (gap <= width) {
    s.outcome = PadOutcome::kAttach;
    new_centre = -0.5 * (in_left + in_right) / cos_tilt;
  } else {
    s.outcome = PadOutcome::kPush;
    new_centre = std::clamp(centre.y(), right_at(next) + 0.5 * width, left_at(next) - 0.5 * width);
  }
  s.pushed = std::abs(new_centre - centre.y());
  if (pushed_before + s.pushed > kMaxPush) return fail(PadFailure::kPushTooFar, pushed_before + s.pushed);
  s.turned = turn;
  s.pose = obj.pose;
  s.pose.linear() = Eigen::AngleAxisd(turn, V::UnitZ()).toRotationMatrix() * obj.pose.linear();
  s.pose.translation() += (new_centre - centre.y()) * across;
  return s;
}

}  // namespace i2a::world
