#include "world/world_sim.h"

#include <algorithm>
#include <cmath>

#include "robot/franka_model.h"
#include "world/compliant_grasp.h"

namespace i2a::world {
namespace {

using V = Eigen::Vector3d;
using robot::Body;

// franka_description's second hand capsule (hand z 0.10, along y) covers the
// open fingers' sweep; the world has the finger boxes for that.
bool is_finger_sweep_capsule(const robot::Capsule& c) { return c.body == Body::kHand && c.a.z() > 0.08; }

double point_segment_distance_sq(const V& p, const V& a, const V& b) {
  const V ab = b - a;
  const double len2 = ab.squaredNorm();
  const double s = len2 > 0.0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (p - (a + s * ab)).squaredNorm();
}

V object_centre(const Object& o) { return o.pose * V(0.0, 0.0, 0.5 * o.shape.h); }

bool within_table(const Table& t, const V& p) {
  return p.x() >= t.min.x() && p.x() <= t.max.x() && p.y() >= t.min.y() && p.y() <= t.max.y();
}

}  // namespace

std::string describe(const Failure& f) {
  const std::string body = f.body >= 0 ? robot::body_name(static_cast<Body>(f.body)) : "";
  const std::string at = " at step " + std::to_string(f.step) + " (" + std::to_string(f.depth * 1000.0) + " mm deep)";
  switch (f.kind) {
    case FailureKind::kNone: return "no failure";
    case FailureKind::kRobotObject: return "robot body " + body + " hit object " + std::to_string(f.object) + at;
    case FailureKind::kRobotTable: return "robot body " + body + " hit the table" + at;
    case FailureKind::kHeldObject: return "held object hit object " + std::to_string(f.object) + at;
    case FailureKind::kHeldTable: return "held object hit the table" + at;
    case FailureKind::kFellOffTable: return "object " + std::to_string(f.object) + " fell off the table at step " + std::to_string(f.step);
    default: break;
  }
  const std::string grasp = "grasp of object " + std::to_string(f.object) + " refused at step " + std::to_string(f.step) + ": ";
  const std::string mm = std::to_string(f.depth * 1000.0) + " mm";
  const std::string deg = std::to_string(f.depth * 180.0 / 3.14159265358979323846) + " deg";
  switch (f.kind) {
    case FailureKind::kGraspTurnTooLarge:
      return grasp + "a box face turned " + deg + " from the pads, within 10 deg of its widest orientation between them (the squeeze could turn it either way)";
    case FailureKind::kGraspOnTop: return grasp + "the pads reach only " + mm + " down its side (at least 5 mm: they close on its top edge)";
    case FailureKind::kGraspBesideThePads: return grasp + "it is beside the pads (" + mm + "; a cylinder's axis at most 11 mm off their centre line, a box face at least 5 mm on them)";
    case FailureKind::kGraspTooWide: return grasp + "it is " + mm + " across the pads, wider than their opening";
    case FailureKind::kGraspHandTilted: return grasp + "the hand is tilted " + deg + " from top-down (at most 15 deg)";
    case FailureKind::kGraspPushTooFar: return grasp + "centring it would push it " + mm + " (at most 20 mm)";
    case FailureKind::kGraspPushedIntoObject: return grasp + "centring it would push it " + mm + " into object " + std::to_string(f.other);
    case FailureKind::kGraspPushedOffSupport: return grasp + "centring it would push it off what it stands on";
    default: break;
  }
  return "?";
}

const char* failure_kind_name(FailureKind kind) {
  switch (kind) {
    case FailureKind::kNone: return "none";
    case FailureKind::kRobotObject: return "robot-object contact";
    case FailureKind::kRobotTable: return "robot-table contact";
    case FailureKind::kHeldObject: return "held object hit an object";
    case FailureKind::kHeldTable: return "held object hit the table";
    case FailureKind::kFellOffTable: return "fell off the table";
    case FailureKind::kGraspTurnTooLarge: return "grasp: turned too far";
    case FailureKind::kGraspOnTop: return "grasp: pads on the top edge";
    case FailureKind::kGraspBesideThePads: return "grasp: beside the pads";
    case FailureKind::kGraspTooWide: return "grasp: too wide";
    case FailureKind::kGraspHandTilted: return "grasp: hand tilted";
    case FailureKind::kGraspPushTooFar: return "grasp: pushed too far";
    case FailureKind::kGraspPushedIntoObject: return "grasp: pushed into an object";
    case FailureKind::kGraspPushedOffSupport: return "grasp: pushed off its support";
  }
  return "?";
}

double arm_clearance(const Scene& scene, const robot::LinkFrames& frames, int skip_object) {
  const robot::BodyPoses bodies = robot::body_poses(frames, robot::kMaxGripperOpening);
  double clearance = 1e9;
  for (const robot::Capsule& c : robot::arm_capsules()) {
    if (is_finger_sweep_capsule(c)) continue;
    const Eigen::Isometry3d& pose = bodies[static_cast<int>(c.body)];
    const V a = pose * c.a, b = pose * c.b;
    const int n = std::max(2, static_cast<int>(std::ceil((b - a).norm() / (0.25 * c.radius))) + 1);
    for (int o = 0; o < scene.object_count; ++o) {
      if (o == skip_object) continue;
      const Object& obj = scene.objects[o];
      const Eigen::Isometry3d inv = obj.pose.inverse();
      for (int k = 0; k < n; ++k) {
        const V p = a + (b - a) * (static_cast<double>(k) / (n - 1));
        clearance = std::min(clearance, signed_distance(obj.shape, inv * p) - c.radius);
      }
    }
  }
  static const std::array<std::vector<V>, 2> finger_samples = [] {
    std::array<std::vector<V>, 2> out;
    for (int f = 0; f < 2; ++f) {
      const robot::FingerBox& box = robot::finger_boxes()[f];
      for (V p : surface_samples(Shape::box(box.half_extent.x(), box.half_extent.y(), 2.0 * box.half_extent.z()), 0.004)) {
        p.z() -= box.half_extent.z();
        out[f].push_back(box.center + p);
      }
    }
    return out;
  }();
  for (int f = 0; f < 2; ++f) {
    const Eigen::Isometry3d& pose = bodies[static_cast<int>(robot::finger_boxes()[f].body)];
    for (int o = 0; o < scene.object_count; ++o) {
      if (o == skip_object) continue;
      const Eigen::Isometry3d to_obj = scene.objects[o].pose.inverse() * pose;
      for (const V& p : finger_samples[f]) clearance = std::min(clearance, signed_distance(scene.objects[o].shape, to_obj * p));
    }
  }
  return clearance;
}

Result<WorldSim> WorldSim::create(const Scene& scene, const robot::JointVector& q, double opening, const WorldOptions& options) {
  if (scene.object_count < 1 || scene.object_count > kMaxObjects) return Status::error("world: scene has " + std::to_string(scene.object_count) + " objects, expected 1.." + std::to_string(kMaxObjects));
  if (!(options.sample_spacing > 0.0005) || !(options.contact_tolerance >= 0.0) || !(options.gripper_speed > 0.0)) {
    return Status::error("world: options need sample_spacing > 0.5 mm, contact_tolerance >= 0 and gripper_speed > 0");
  }
  for (double v : q) {
    if (!std::isfinite(v)) return Status::error("world: initial joint position is not finite");
  }
  if (!(opening >= 0.0 && opening <= robot::kMaxGripperOpening)) return Status::error("world: initial opening " + std::to_string(opening) + " outside [0, 0.08]");
  WorldSim w;
  w.scene_ = scene;
  w.options_ = options;
  w.opening_ = opening;
  size_t most = 0;
  for (int o = 0; o < scene.object_count; ++o) {
    w.samples_[o] = surface_samples(scene.objects[o].shape, options.sample_spacing);
    w.bottoms_[o] = bottom_samples(scene.objects[o].shape, options.sample_spacing);
    most = std::max(most, w.samples_[o].size());
  }
  w.scratch_.resize(most);
  for (int f = 0; f < 2; ++f) {
    const robot::FingerBox& box = robot::finger_boxes()[f];
    Shape s = Shape::box(box.half_extent.x(), box.half_extent.y(), 2.0 * box.half_extent.z());
    for (V p : surface_samples(s, options.sample_spacing)) {
      p.z() -= box.half_extent.z();
      w.finger_samples_[f].push_back(box.center + p);
    }
  }
  w.update_kinematics(q);
  return w;
}

void WorldSim::update_kinematics(const robot::JointVector& q) {
  q_ = q;
  frames_ = robot::forward_kinematics(q, robot_base_pose());
  bodies_ = robot::body_poses(frames_, opening_);
}

RobotDrawing WorldSim::drawing() const {
  RobotDrawing d;
  d.base = Eigen::Isometry3d::Identity();  // frames_ are already in the world
  d.frames = frames_;
  d.opening = opening_;
  return d;
}

GraspEvent WorldSim::step(const robot::JointVector& q, double target_opening, double dt) {
  ++step_;
  update_kinematics(q);
  GraspEvent event = GraspEvent::kNone;
  update_gripper(std::clamp(target_opening, 0.0, robot::kMaxGripperOpening), dt, &event);
  if (held_ >= 0) scene_.objects[held_].pose = frames_.hand * held_in_hand_;
  bodies_ = robot::body_poses(frames_, opening_);
  contact_this_step_ = false;
  check_contacts();
  if (contact_this_step_) ++contact_steps_;
  return event;
}

void WorldSim::update_gripper(double target, double dt, GraspEvent* event) {
  const double stride = options_.gripper_speed * dt;
  moving_ = false;
  if (target < opening_) {
    if (held_ >= 0) return;  // the fingers rest on the held object
    const double next = std::max(target, opening_ - stride);
    // Rule 2: an object already centred and square to the pads is attached
    // as it always was (the expert's grasps, bit for bit), others compliantly.
    if (try_grasp(next)) {
      *event = GraspEvent::kGrasped;
      return;
    }
    moving_ = next != opening_;
    opening_ = next;
    return;
  }
  pushed_.fill(0.0);  // a close ends when the gripper stops or opens
  refused_.fill(false);
  if (target > opening_) {
    opening_ = std::min(target, opening_ + stride);
    moving_ = true;
    if (held_ >= 0 && opening_ > held_width_ + 0.001) {
      release();
      *event = GraspEvent::kReleased;
    }
  }
}

std::optional<WorldSim::ExactGrasp> WorldSim::exact_grasp(int o, double next) const {
  const Eigen::Isometry3d& hand = frames_.hand;
  const V left = hand * V(0.0, 0.5 * opening_, robot::kTcpOffset), right = hand * V(0.0, -0.5 * opening_, robot::kTcpOffset);
  const Object& obj = scene_.objects[o];
  const Eigen::Isometry3d inv = obj.pose.inverse();
  const V l = inv * left, r = inv * right;
  // A pad touching the surface, or into it by less than half the contact
  // tolerance (the arm follows its path to ~0.1 mm), still counts as outside.
  const double touch = -0.5 * options_.contact_tolerance;
  if (signed_distance(obj.shape, l) < touch || signed_distance(obj.shape, r) < touch) return std::nullopt;
  const V d = r - l;  // t in [0, 1] spans the pads
  const std::optional<RayHit> from_left = ray_hit(obj.shape, l, d);
  const std::optional<RayHit> from_right = ray_hit(obj.shape, r, -d);
  if (!from_left || !from_right || from_left->t >= 1.0 || from_right->t >= 1.0) return std::nullopt;
  const double t_in = from_left->t, t_out = 1.0 - from_right->t;
  const double chord = (t_out - t_in) * opening_;
  if (chord <= 0.002 || next > chord + 1e-6) return std::nullopt;
  // Both pads touch: the chord, and its middle along -y from the left pad.
  return ExactGrasp{chord, -0.5 * opening_ + 0.5 * (t_in + t_out) * opening_};
}

bool WorldSim::try_grasp(double next) {
  const Eigen::Isometry3d& hand = frames_.hand;
  const double touch = 0.5 * options_.contact_tolerance;
  for (int o = 0; o < scene_.object_count; ++o) {
    if (refused_[o]) continue;
    const std::optional<ExactGrasp> exact = exact_grasp(o, next);
    const PadStep s = close_pads(scene_.objects[o], hand, opening_, next, pushed_[o], options_.contact_tolerance);
    // The exact rule when the pads' chord through the TCP is already the
    // width the compliant rule would grip: centre the chord on the TCP.
    const bool compliant_differs = (s.outcome == PadOutcome::kPush || s.outcome == PadOutcome::kAttach) && std::abs(s.width - (exact ? exact->chord : 0.0)) > touch;
    if (exact && !compliant_differs) {
      scene_.objects[o].pose.translation() += exact->mid * hand.linear().col(1);
      opening_ = exact->chord;
      held_width_ = exact->chord;
      held_ = o;
      held_in_hand_ = hand.inverse() * scene_.objects[o].pose;
      return true;
    }
    if (s.outcome == PadOutcome::kNone) continue;
    if (s.outcome == PadOutcome::kFail) {
      static constexpr FailureKind kKinds[] = {FailureKind::kNone, FailureKind::kGraspTurnTooLarge, FailureKind::kGraspOnTop, FailureKind::kGraspBesideThePads,
                                               FailureKind::kGraspTooWide, FailureKind::kGraspHandTilted, FailureKind::kGraspPushTooFar};
      record(kKinds[static_cast<int>(s.failure)], -1, o, s.amount);
      refused_[o] = true;
      continue;
    }
    // The pads move it: not into another object, not off what it stands on.
    int other = -1;
    const double depth = deepest_overlap(o, s.pose, &other);
    if (depth > options_.contact_tolerance) {
      record(FailureKind::kGraspPushedIntoObject, -1, o, depth, other);
      refused_[o] = true;
      continue;
    }
    if (supported(o, scene_.objects[o].pose) && !supported(o, s.pose)) {
      record(FailureKind::kGraspPushedOffSupport, -1, o, s.pushed);
      refused_[o] = true;
      continue;
    }
    scene_.objects[o].pose = s.pose;
    pushed_[o] += s.pushed;
    if (s.outcome == PadOutcome::kAttach) {
      opening_ = s.width;
      held_width_ = s.width;
      held_ = o;
      held_in_hand_ = hand.inverse() * s.pose;
      return true;
    }
  }
  return false;
}

double WorldSim::deepest_overlap(int o, const Eigen::Isometry3d& pose, int* other) {
  const Object& moved = scene_.objects[o];
  const size_t n = samples_[o].size();
  for (size_t k = 0; k < n; ++k) scratch_[k] = pose * samples_[o][k];
  const V centre = pose * V(0.0, 0.0, 0.5 * moved.shape.h);
  const Eigen::Isometry3d inv_moved = pose.inverse();
  double worst = 0.0;
  for (int p = 0; p < scene_.object_count; ++p) {
    if (p == o) continue;
    const Object& obj = scene_.objects[p];
    if ((object_centre(obj) - centre).norm() > obj.shape.bounding_radius() + moved.shape.bounding_radius()) continue;
    const Eigen::Isometry3d inv = obj.pose.inverse();
    double deepest = 0.0;
    for (size_t k = 0; k < n; ++k) deepest = std::max(deepest, -signed_distance(obj.shape, inv * scratch_[k]));
    const Eigen::Isometry3d to_moved = inv_moved * obj.pose;
    for (const V& s : samples_[p]) deepest = std::max(deepest, -signed_distance(moved.shape, to_moved * s));
    if (deepest > worst) worst = deepest, *other = p;
  }
  return worst;
}

bool WorldSim::supported(int o, const Eigen::Isometry3d& pose) const {
  // Under the centre of its bottom face, within the contact tolerance: the
  // table top or another object's top.
  const double tol = options_.contact_tolerance;
  const V p = pose.translation();
  if (within_table(scene_.table, p) && std::abs(p.z() - scene_.table.height) <= tol) return true;
  constexpr double kAbove = 0.002;
  const V from = p + V(0.0, 0.0, kAbove), down(0.0, 0.0, -1.0);
  for (int q = 0; q < scene_.object_count; ++q) {
    if (q == o) continue;
    const Eigen::Isometry3d inv = scene_.objects[q].pose.inverse();
    const std::optional<RayHit> hit = ray_hit(scene_.objects[q].shape, inv * from, inv.linear() * down);
    if (hit && std::abs(hit->t - kAbove) <= tol) return true;
  }
  return false;
}

void WorldSim::release() {
  Object& obj = scene_.objects[held_];
  const int dropped = held_;
  held_ = -1;
  constexpr double kLift = 0.002;
  double drop = 1e9;
  int support = kNothing;
  const V down(0.0, 0.0, -1.0);
  for (const V& b : bottoms_[dropped]) {
    const V p = obj.pose * b + V(0.0, 0.0, kLift);
    double best = 1e9;
    int best_id = kNothing;
    if (within_table(scene_.table, p) && p.z() >= scene_.table.height) {
      best = p.z() - scene_.table.height;
      best_id = kTableId;
    } else if (p.z() >= 0.0) {
      best = p.z();
      best_id = kFloorId;
    }
    for (int o = 0; o < scene_.object_count; ++o) {
      if (o == dropped) continue;
      const Object& other = scene_.objects[o];
      const Eigen::Isometry3d inv = other.pose.inverse();
      const std::optional<RayHit> hit = ray_hit(other.shape, inv * p, inv.linear() * down);
      if (hit && hit->t < best) best = hit->t, best_id = o;
    }
    if (best < drop) drop = best, support = best_id;
  }
  drop = std::max(0.0, drop - kLift);
  obj.pose.translation().z() -= drop;
  last_support_ = support;
  if (support == kFloorId || support == kNothing) record(FailureKind::kFellOffTable, -1, dropped, 0.0);
}

void WorldSim::record(FailureKind kind, int body, int object, double depth, int other) {
  contact_this_step_ = true;
  if (first_failure_.kind != FailureKind::kNone) return;
  first_failure_ = Failure{kind, step_, body, object, depth, other};
}

void WorldSim::check_contacts() {
  const double tol = options_.contact_tolerance;
  const Table& table = scene_.table;
  // Robot capsules.
  for (const robot::Capsule& c : robot::arm_capsules()) {
    if (is_finger_sweep_capsule(c)) continue;
    const Eigen::Isometry3d& pose = bodies_[static_cast<int>(c.body)];
    const V a = pose * c.a, b = pose * c.b;
    const double low = std::min(a.z(), b.z()) - c.radius;
    // link0 and link1 are the base, mounted on the table.
    const bool mounted = c.body == Body::kLink0 || c.body == Body::kLink1;
    if (!mounted && low < table.height - tol && (within_table(table, a) || within_table(table, b))) {
      record(FailureKind::kRobotTable, static_cast<int>(c.body), -1, table.height - low);
    }
    const int n = std::max(2, static_cast<int>(std::ceil((b - a).norm() / (0.25 * c.radius))) + 1);
    for (int o = 0; o < scene_.object_count; ++o) {
      if (o == held_) continue;
      const Object& obj = scene_.objects[o];
      const double reach = c.radius + obj.shape.bounding_radius();
      if (point_segment_distance_sq(object_centre(obj), a, b) > reach * reach) continue;
      const Eigen::Isometry3d inv = obj.pose.inverse();
      for (int k = 0; k < n; ++k) {
        const V p = a + (b - a) * (static_cast<double>(k) / (n - 1));
        const double depth = c.radius - signed_distance(obj.shape, inv * p);
        if (depth > tol) {
          record(FailureKind::kRobotObject, static_cast<int>(c.body), o, depth);
          break;
        }
      }
    }
  }
  // Finger boxes.
  for (int f = 0; f < 2; ++f) {
    const robot::FingerBox& box = robot::finger_boxes()[f];
    const Eigen::Isometry3d& pose = bodies_[static_cast<int>(box.body)];
    const V centre = pose * box.center;
    double low = 1e9;
    for (int k = 0; k < 8; ++k) {
      const V corner = box.center + V((k & 1) ? 1.0 : -1.0, (k & 2) ? 1.0 : -1.0, (k & 4) ? 1.0 : -1.0).cwiseProduct(box.half_extent);
      low = std::min(low, (pose * corner).z());
    }
    if (low < table.height - tol && within_table(table, centre)) record(FailureKind::kRobotTable, static_cast<int>(box.body), -1, table.height - low);
    const double box_radius = box.half_extent.norm();
    const Eigen::Isometry3d box_inv = pose.inverse();
    for (int o = 0; o < scene_.object_count; ++o) {
      if (o == held_) continue;
      const Object& obj = scene_.objects[o];
      if ((object_centre(obj) - centre).norm() > box_radius + obj.shape.bounding_radius()) continue;
      const Eigen::Isometry3d to_obj = obj.pose.inverse() * pose;
      double deepest = 0.0;
      for (const V& s : finger_samples_[f]) deepest = std::max(deepest, -signed_distance(obj.shape, to_obj * s));
      const Eigen::Isometry3d to_box = box_inv * obj.pose;
      for (const V& s : samples_[o]) {
        const V q = (to_box * s - box.center).cwiseAbs();
        const V inside = box.half_extent - q;
        if (inside.minCoeff() > 0.0) deepest = std::max(deepest, inside.minCoeff());
      }
      if (deepest > tol) record(FailureKind::kRobotObject, static_cast<int>(box.body), o, deepest);
    }
  }
  if (held_ < 0) return;
  // The held object against the table and the other objects.
  const Object& held = scene_.objects[held_];
  const size_t n = samples_[held_].size();
  double low = 1e9;
  for (size_t k = 0; k < n; ++k) {
    scratch_[k] = held.pose * samples_[held_][k];
    low = std::min(low, scratch_[k].z());
  }
  if (low < table.height - tol && within_table(table, object_centre(held))) record(FailureKind::kHeldTable, -1, held_, table.height - low);
  const Eigen::Isometry3d held_inv = held.pose.inverse();
  for (int o = 0; o < scene_.object_count; ++o) {
    if (o == held_) continue;
    const Object& obj = scene_.objects[o];
    if ((object_centre(obj) - object_centre(held)).norm() > obj.shape.bounding_radius() + held.shape.bounding_radius()) continue;
    const Eigen::Isometry3d inv = obj.pose.inverse();
    double deepest = 0.0;
    for (size_t k = 0; k < n; ++k) deepest = std::max(deepest, -signed_distance(obj.shape, inv * scratch_[k]));
    const Eigen::Isometry3d to_held = held_inv * obj.pose;
    for (const V& s : samples_[o]) deepest = std::max(deepest, -signed_distance(held.shape, to_held * s));
    if (deepest > tol) record(FailureKind::kHeldObject, -1, o, deepest);
  }
}

}  // namespace i2a::world
