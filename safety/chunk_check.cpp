#include "safety/chunk_check.h"

#include <algorithm>
#include <cmath>
#include <string>

#include <fcl/geometry/octree/octree.h>
#include <fcl/narrowphase/collision.h>
#include <octomap/OcTree.h>

#include "motion/path_trajectory.h"
#include "robot/arm_kinematics.h"
#include "robot/franka_model.h"

namespace i2a::safety {
namespace {

using robot::Body;
using robot::JointVector;
using robot::kArmDof;

bool aabb_overlap(const fcl::CollisionObjectd& a, const fcl::CollisionObjectd& b) {
  return a.getAABB().overlap(b.getAABB());
}

// The gap between two disjoint bounding boxes: a lower bound of the
// distance between what they hold.
double aabb_gap(const fcl::CollisionObjectd& a, const fcl::CollisionObjectd& b) {
  const fcl::AABBd& x = a.getAABB();
  const fcl::AABBd& y = b.getAABB();
  double gap2 = 0.0;
  for (int k = 0; k < 3; ++k) {
    const double g = std::max(x.min_[k] - y.max_[k], y.min_[k] - x.max_[k]);
    if (g > 0.0) gap2 += g * g;
  }
  return std::sqrt(gap2);
}

// Collision of two objects; `where` gets a contact point when they collide.
bool collide(const fcl::CollisionObjectd& a, const fcl::CollisionObjectd& b, Eigen::Vector3d* where) {
  fcl::CollisionRequestd request;
  fcl::CollisionResultd result;
  fcl::collide(&a, &b, request, result);
  if (!result.isCollision()) return false;
  // Only a rejection pays for the contact point.
  fcl::CollisionRequestd with_contact(1, true);
  fcl::CollisionResultd contact;
  fcl::collide(&a, &b, with_contact, contact);
  *where = contact.numContacts() > 0 ? contact.getContact(0).pos
                                     : 0.5 * (a.getAABB().center() + b.getAABB().center());
  return true;
}

const char* joint_name(int j) {
  static constexpr const char* kNames[kArmDof] = {"joint1", "joint2", "joint3", "joint4",
                                                  "joint5", "joint6", "joint7"};
  return kNames[j];
}

bool finite(const JointVector& v) {
  for (double x : v) {
    if (!std::isfinite(x)) return false;
  }
  return true;
}

}  // namespace

Result<ChunkChecker> ChunkChecker::create(const Scene& scene, const CheckOptions& options) {
  if (!(options.margin >= 0.001 && options.margin <= 0.2)) {
    return Status::error("check: margin must lie in [0.001, 0.2] m, got " + std::to_string(options.margin));
  }
  if (!(options.place_tolerance >= 0.0 && options.place_tolerance < 1.0)) {
    return Status::error("check: place tolerance must lie in [0, 1) m");
  }
  if (options.model.kinematics == robot::ArmKinematics::kSerialChain) {
    size_t spheres = 0;
    for (size_t n : options.model.chain.sphere_count) spheres += n;
    // Without volumes nothing could collide: the check would prove nothing.
    if (spheres == 0) {
      return Status::error(std::string("check: the arm '") + options.model.name_cstr() +
                           "' has no collision spheres (its config's `sphere =` lines)");
    }
  }
  if (!same_geometry(scene.options().arm, options.model)) {
    return Status::error(std::string("check: the scene was built for the arm '") + scene.options().arm.name_cstr() +
                         "', the check is for '" + options.model.name_cstr() +
                         "' (another kinematic chain or other volumes): build the scene with SceneOptions::arm = the "
                         "checked arm");
  }
  return ChunkChecker(scene, options);
}

ChunkChecker::ChunkChecker(const Scene& scene, const CheckOptions& options)
    : scene_(&scene), options_(options), geometry_(options.model, options.margin),
      bodies_(arm_bodies(options.model, options.margin)) {
  if (scene.has_held_object()) {
    const double res = scene.options().resolution;
    held_dilate_ = static_cast<int>(std::ceil(options.margin / res));
    held_ = octree_object(build_octree(scene.held_points_in_hand(), res, held_dilate_));
    // From link7's origin (the Franka's sits 0.107 m behind the hand along its z).
    double extent = 0.0;
    for (const Eigen::Vector3d& p : scene.held_points_in_hand()) {
      extent = std::max(extent, (p - bodies_.last_link_in_hand).norm());
    }
    extent += (held_dilate_ + 1) * res * std::sqrt(3.0);
    for (int j = 0; j < kArmDof; ++j) held_lever_[j] = bodies_.to_last_link[j] + extent;
  }
}

void ChunkChecker::reset_clearances() { clearance_.fill(0.0); }

// A lower bound of the distance from element i to the scene's occupied
// leaves, capped at kClearanceLookahead; <= 0 when a leaf may touch it (then
// FCL decides exactly). Each leaf cube (centre c, half size h) is bounded by
// its circumscribed ball: the cube is at least |c - volume| - h*sqrt(3) away.
// Only leaves inside the element's box grown by the lookahead can be nearer.
double ChunkChecker::leaf_clearance(int i) const {
  const fcl::AABBd& box = geometry_.element(i).getAABB();
  const double look = kClearanceLookahead;
  const octomap::point3d lo(static_cast<float>(box.min_.x() - look), static_cast<float>(box.min_.y() - look),
                            static_cast<float>(box.min_.z() - look));
  const octomap::point3d hi(static_cast<float>(box.max_.x() + look), static_cast<float>(box.max_.y() + look),
                            static_cast<float>(box.max_.z() + look));
  Eigen::Vector3d a, b;
  double radius = 0.0;
  Eigen::Isometry3d to_box = Eigen::Isometry3d::Identity();
  if (geometry_.is_box(i)) {
    to_box = geometry_.box_pose(i).inverse();
  } else {
    geometry_.segment(i, &a, &b, &radius);
  }
  const Eigen::Vector3d ab = b - a;
  const double ab2 = std::max(ab.squaredNorm(), 1e-30);
  double clearance = look;
  const octomap::OcTree& tree = *scene_->octomap();
  for (auto it = tree.begin_leafs_bbx(lo, hi), end = tree.end_leafs_bbx(); it != end; ++it) {
    if (!tree.isNodeOccupied(*it)) continue;
    const octomap::point3d pc = it.getCoordinate();
    const Eigen::Vector3d c(static_cast<double>(pc.x()), static_cast<double>(pc.y()), static_cast<double>(pc.z()));
    const double cube = 0.5 * it.getSize() * std::sqrt(3.0);
    double d;
    if (geometry_.is_box(i)) {
      const Eigen::Vector3d local = to_box * c;
      d = (local.cwiseAbs() - geometry_.box_half_extent(i)).cwiseMax(0.0).norm();
    } else {
      const double t = std::clamp((c - a).dot(ab) / ab2, 0.0, 1.0);
      d = (c - (a + t * ab)).norm() - radius;
    }
    clearance = std::min(clearance, d - cube);
    if (clearance <= 0.0) return clearance;
  }
  return clearance;
}

void ChunkChecker::advance_clearances(const JointVector& bound, double step) {
  std::array<double, robot::kBodyCount> moved{};
  for (int b = 0; b < robot::kBodyCount; ++b) {
    for (int j = 0; j < kArmDof; ++j) moved[b] += bodies_.lever[b][j] * bound[j];
    moved[b] *= step;
  }
  for (int i = 0; i < geometry_.element_count(); ++i) clearance_[i] -= moved[static_cast<int>(geometry_.body(i))];
}

double ChunkChecker::max_point_speed(const JointVector& bound, bool holding) const {
  double speed = 0.0;
  for (int b = 0; b < robot::kBodyCount; ++b) {
    double v = 0.0;
    for (int j = 0; j < kArmDof; ++j) v += bodies_.lever[b][j] * bound[j];
    speed = std::max(speed, v);
  }
  if (holding) {
    double v = 0.0;
    for (int j = 0; j < kArmDof; ++j) v += held_lever_[j] * bound[j];
    speed = std::max(speed, v);
  }
  return speed;
}

ChunkChecker::StateFailure ChunkChecker::check_state(const JointVector& q, double opening, bool holding,
                                                     bool allow_held_contact) {
  StateFailure f;
  const robot::LinkFrames frames = robot::arm_forward_kinematics(options_.model, q, scene_->options().base);
  geometry_.set_state(frames, opening);
  const int n = geometry_.element_count();
  auto fail = [&](Reason reason, const char* body, ObstacleKind kind, const char* obstacle,
                  const Eigen::Vector3d& where) {
    f.failed = true;
    f.reason = reason;
    f.body = body;
    f.kind = kind;
    f.obstacle = obstacle;
    f.where = where;
    return f;
  };
  Eigen::Vector3d where;
  // Self-collision of non-adjacent bodies.
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      const Body a = geometry_.body(i), b = geometry_.body(j);
      if (bodies_.self_collision_allowed[static_cast<int>(a)][static_cast<int>(b)]) continue;
      if (!aabb_overlap(geometry_.element(i), geometry_.element(j))) continue;
      if (collide(geometry_.element(i), geometry_.element(j), &where)) {
        return fail(Reason::kSelfCollision, robot::body_name(a), ObstacleKind::kBody, robot::body_name(b), where);
      }
    }
  }
  // The table plane (link0 stands on it, link1's volume reaches into link0's).
  if (const fcl::CollisionObjectd* table = scene_->table()) {
    const double table_z = scene_->options().table_z;
    for (int i = 0; i < n; ++i) {
      if (!bodies_.against_table[static_cast<int>(geometry_.body(i))]) continue;
      if (geometry_.element(i).getAABB().min_.z() > table_z) continue;
      if (collide(geometry_.element(i), *table, &where)) {
        return fail(Reason::kCollision, robot::body_name(geometry_.body(i)), ObstacleKind::kPlane, "table", where);
      }
    }
  }
  // Workspace walls bound the hand, the fingers (a chain: link7), and the held object below.
  for (int w = 0; w < scene_->wall_count(); ++w) {
    for (int i = 0; i < n; ++i) {
      if (!bodies_.against_walls[static_cast<int>(geometry_.body(i))]) continue;
      if (collide(geometry_.element(i), scene_->wall(w), &where)) {
        return fail(Reason::kOutsideWorkspace, robot::body_name(geometry_.body(i)), ObstacleKind::kWall,
                    Scene::wall_name(w), where);
      }
    }
  }
  // The scene's octree. An element whose clearance, measured at an earlier
  // state of this path, exceeds everything it can have moved since is free
  // without a query (clearance_ is reduced by each step's motion bound).
  if (const fcl::CollisionObjectd* tree = scene_->octree()) {
    for (int i = 0; i < n; ++i) {
      if (clearance_[i] > 0.0) continue;
      if (!aabb_overlap(geometry_.element(i), *tree)) {
        clearance_[i] = aabb_gap(geometry_.element(i), *tree);
        continue;
      }
      const double d = leaf_clearance(i);
      if (d > 0.0) {
        clearance_[i] = d;
        continue;
      }
      if (collide(geometry_.element(i), *tree, &where)) {
        return fail(Reason::kCollision, robot::body_name(geometry_.body(i)), ObstacleKind::kPoint, "scene", where);
      }
    }
  }
  if (holding && held_) {
    held_->setTransform(frames.hand);
    held_->computeAABB();
    // A placing chunk sets the object down: near its last pose the held
    // object may touch the table as it may touch the scene's points.
    if (const fcl::CollisionObjectd* table = scene_->table(); table != nullptr && !allow_held_contact) {
      if (held_->getAABB().min_.z() <= scene_->options().table_z && collide(*held_, *table, &where)) {
        return fail(Reason::kCollision, "held_object", ObstacleKind::kPlane, "table", where);
      }
    }
    for (int w = 0; w < scene_->wall_count(); ++w) {
      if (collide(*held_, scene_->wall(w), &where)) {
        return fail(Reason::kOutsideWorkspace, "held_object", ObstacleKind::kWall, Scene::wall_name(w), where);
      }
    }
    if (const fcl::CollisionObjectd* tree = scene_->octree(); tree != nullptr && !allow_held_contact) {
      if (aabb_overlap(*held_, *tree)) {
        if (collide(*held_, *tree, &where)) {
          return fail(Reason::kCollision, "held_object", ObstacleKind::kPoint, "scene", where);
        }
      }
    }
    // Against the arm itself (not the wrist, hand and fingers that carry it,
    // whose sweep capsule holds it by construction).
    for (int i = 0; i < n; ++i) {
      if (bodies_.held_contact_allowed[static_cast<int>(geometry_.body(i))]) continue;
      if (aabb_overlap(geometry_.element(i), *held_) && collide(geometry_.element(i), *held_, &where)) {
        return fail(Reason::kSelfCollision, "held_object", ObstacleKind::kBody, robot::body_name(geometry_.body(i)),
                    where);
      }
    }
  }
  return f;
}

namespace {

// The time at which the loop would reach path parameter s: the path timed as
// motion::PathTrajectory times it, s(t) inverted by bisection (s(t) never
// decreases). NaN when the path cannot be timed.
double time_at(const motion::JointPath& path, const robot::ArmModel& model, double s, double v0, double a0) {
  motion::PathTrajectory trajectory;
  if (!trajectory.plan(path, model, v0, a0).is_ok()) return std::nan("");
  double lo = 0.0, hi = trajectory.duration();
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    if (trajectory.at(mid).s < s) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  return hi;
}

}  // namespace

CheckResult ChunkChecker::check(const motion::PathStart& start, double start_opening,
                                std::span<const ChunkPose> chunk, double start_path_speed,
                                double start_path_acceleration) {
  CheckResult r = check_chunk(start, start_opening, chunk);
  Verdict& v = r.verdict;
  if (!v.accepted && std::isfinite(v.s) && r.path.waypoint_count() > 0) {
    v.t = time_at(r.path, options_.model, v.s, start_path_speed, start_path_acceleration);
  }
  return r;
}

Verdict ChunkChecker::check_path(const motion::JointPath& path, const PathGripper& gripper, double start_path_speed,
                                 double start_path_acceleration) {
  Verdict v;
  auto reject = [&](const char* body, int index) {
    v.accepted = false;
    v.reason = Reason::kNonFiniteInput;
    v.body = body;
    v.chunk_index = index;
    return v;
  };
  const int count = path.waypoint_count();
  if (count == 0) return reject("path", -1);
  if (!std::isfinite(gripper.start_opening) || !std::isfinite(start_path_speed) ||
      !std::isfinite(start_path_acceleration)) {
    return reject("start_state", -1);
  }
  int previous = -1;
  for (const GripperEvent& e : gripper.events) {
    const bool width_ok = e.kind == GripperEvent::Kind::kClose ||
                          (std::isfinite(e.width) && e.width >= 0.0 && e.width <= options_.model.max_gripper_opening);
    if (e.waypoint < -1 || e.waypoint >= count || e.waypoint < previous || !width_ok) {
      return reject("gripper_event", std::clamp(e.waypoint, -1, count - 1));
    }
    previous = e.waypoint;
  }
  std::array<int, motion::JointPath::kMaxWaypoints> index{};
  for (int k = 0; k < count; ++k) index[k] = k;
  reset_clearances();
  check_along(path, gripper.start_opening, gripper.events,
              std::span<const int>(index.data(), static_cast<size_t>(count)), &v);
  if (!v.accepted && std::isfinite(v.s)) {
    v.t = time_at(path, options_.model, v.s, start_path_speed, start_path_acceleration);
  }
  return v;
}

CheckResult ChunkChecker::check_chunk(const motion::PathStart& start, double start_opening,
                                      std::span<const ChunkPose> chunk) {
  CheckResult r;
  reset_clearances();
  Verdict& v = r.verdict;
  auto reject = [&](Reason reason, int index) {
    v.accepted = false;
    v.reason = reason;
    v.chunk_index = index;
    return r;
  };
  // Input: finite, non-empty, within capacity, unit-able quaternions.
  if (!finite(start.q) || !finite(start.dq_ds) || !finite(start.d2q_ds2) || !std::isfinite(start_opening)) {
    v.body = "start_state";
    return reject(Reason::kNonFiniteInput, -1);
  }
  if (chunk.empty() || chunk.size() > static_cast<size_t>(motion::JointPath::kMaxWaypoints)) {
    v.body = "chunk_length";
    return reject(Reason::kNonFiniteInput, -1);
  }
  for (size_t i = 0; i < chunk.size(); ++i) {
    const ChunkPose& p = chunk[i];
    if (!p.position.allFinite() || !p.quaternion_xyzw.allFinite() || !std::isfinite(p.openness) ||
        p.quaternion_xyzw.norm() < 1e-6) {
      return reject(Reason::kNonFiniteInput, static_cast<int>(i));
    }
  }
  const robot::ArmModel& limits = options_.model;
  for (int j = 0; j < kArmDof; ++j) {
    if (start.q[j] < limits.lower[j] || start.q[j] > limits.upper[j]) {
      v.obstacle_kind = ObstacleKind::kJointLimit;
      v.obstacle = joint_name(j);
      v.s = 0.0;
      return reject(Reason::kJointLimit, 0);
    }
  }
  // Poses: workspace, then inverse kinematics seeded by the previous solution.
  const Eigen::Isometry3d to_base = scene_->options().base.inverse();
  JointVector seed = start.q;
  std::array<JointVector, motion::JointPath::kMaxWaypoints> waypoints{};
  int count = 0;
  const JointVector* previous = &start.q;
  for (size_t i = 0; i < chunk.size(); ++i) {
    const ChunkPose& p = chunk[i];
    const int index = static_cast<int>(i);
    if (const auto& w = scene_->options().workspace) {
      if ((p.position.array() < w->min.array()).any() || (p.position.array() > w->max.array()).any()) {
        v.where = p.position;
        v.body = "tcp";
        v.obstacle_kind = ObstacleKind::kWall;
        v.obstacle = "workspace";
        return reject(Reason::kOutsideWorkspace, index);
      }
    }
    const Eigen::Vector4d& xyzw = p.quaternion_xyzw;
    Eigen::Isometry3d target = Eigen::Isometry3d::Identity();
    target.linear() = Eigen::Quaterniond(xyzw[3], xyzw[0], xyzw[1], xyzw[2]).normalized().toRotationMatrix();
    target.translation() = p.position;
    const IkResult ik = solve_ik(options_.model, to_base * target, seed, options_.ik);
    if (ik.outcome != IkOutcome::kSolved) {
      v.where = p.position;
      v.body = "tcp";
      if (ik.outcome == IkOutcome::kJointLimit) {
        v.obstacle_kind = ObstacleKind::kJointLimit;
        v.obstacle = joint_name(ik.limit_joint);
        return reject(Reason::kJointLimit, index);
      }
      return reject(Reason::kUnreachable, index);
    }
    r.ik_solutions[r.ik_count++] = ik.q;
    seed = ik.q;
    // A pose the arm is already at adds no knot (JointPath needs distinct knots).
    double d2 = 0.0;
    for (int j = 0; j < kArmDof; ++j) d2 += (ik.q[j] - (*previous)[j]) * (ik.q[j] - (*previous)[j]);
    if (std::sqrt(d2) <= 10 * motion::JointPath::kMinKnotDistance) continue;
    waypoints[count] = ik.q;
    r.waypoint_chunk_index[count] = index;
    previous = &waypoints[count];
    ++count;
  }

  if (count == 0) {
    // Every pose is the start: check the start state once.
    const bool holding = scene_->has_held_object() && start_opening < scene_->options().gripper_closed_below;
    const StateFailure f =
        check_state(start.q, std::clamp(start_opening, 0.0, options_.model.max_gripper_opening), holding, false);
    if (f.failed) {
      v.accepted = false;
      v.reason = f.reason;
      v.body = f.body;
      v.obstacle_kind = f.kind;
      v.obstacle = f.obstacle;
      v.where = f.where;
      v.s = 0.0;
      v.chunk_index = 0;
    }
    v.states_checked = 1;
    return r;
  }
  if (Status st = r.path.build(start, std::span<const JointVector>(waypoints.data(), static_cast<size_t>(count)));
      !st.is_ok()) {
    // Validated above; a failure here is a path that cannot be built from
    // these solutions, never something to move along.
    return reject(Reason::kUnreachable, r.waypoint_chunk_index[0]);
  }
  // The gripper as events on the waypoints: the poses up to waypoint k (and
  // the repeats of it after) open the fingers once it is reached when any
  // of them is open.
  std::array<GripperEvent, motion::JointPath::kMaxWaypoints> events{};
  int event_count = 0;
  for (int seg = 0; seg < count; ++seg) {
    const int first_pose = seg == 0 ? 0 : r.waypoint_chunk_index[seg - 1] + 1;
    const int last_pose = seg == count - 1 ? static_cast<int>(chunk.size()) - 1 : r.waypoint_chunk_index[seg];
    bool opens = false;
    for (int p = first_pose; p <= last_pose; ++p) opens = opens || chunk[static_cast<size_t>(p)].openness >= options_.gripper_open_above;
    if (opens) events[event_count++] = GripperEvent{seg, GripperEvent::Kind::kOpen, options_.model.max_gripper_opening};
  }
  check_along(r.path, start_opening, std::span<const GripperEvent>(events.data(), static_cast<size_t>(event_count)),
              std::span<const int>(r.waypoint_chunk_index.data(), static_cast<size_t>(count)), &v);
  return r;
}

void ChunkChecker::check_along(const motion::JointPath& path, double start_opening,
                               std::span<const GripperEvent> events, std::span<const int> report_index, Verdict* out) {
  Verdict& v = *out;
  const robot::ArmModel& limits = options_.model;
  const int count = path.waypoint_count();
  const bool held_at_start = scene_->has_held_object() && start_opening < scene_->options().gripper_closed_below;
  const bool placing = held_at_start && !events.empty() && events.back().waypoint == count - 1 &&
                       events.back().kind == GripperEvent::Kind::kOpen;
  const Eigen::Vector3d last_tcp =
      (scene_->options().base * robot::arm_forward_kinematics(options_.model, path.position(path.length())).tcp)
          .translation();

  double opening = std::clamp(start_opening, 0.0, options_.model.max_gripper_opening);
  bool holding = held_at_start;
  int states = 0;
  auto state_failure = [&](const StateFailure& f, double s, int index) {
    v.accepted = false;
    v.reason = f.reason;
    v.body = f.body;
    v.obstacle_kind = f.kind;
    v.obstacle = f.obstacle;
    v.where = f.where;
    v.s = s;
    v.chunk_index = index;
    v.states_checked = states;
  };

  const double margin = options_.margin;
  // The events of waypoint k (-1: the start): fingers that open are checked
  // on the way out in steps no larger than the margin; an object released
  // there stays behind and is no longer carried.
  size_t next_event = 0;
  auto gripper_actions = [&](int waypoint, const JointVector& q, double s, int index) {
    for (; next_event < events.size() && events[next_event].waypoint == waypoint; ++next_event) {
      const GripperEvent& e = events[next_event];
      if (e.kind != GripperEvent::Kind::kOpen || e.width <= opening) continue;
      const double next = e.width;
      const int steps = static_cast<int>(std::ceil((next - opening) / margin));
      for (int k = 1; k <= steps; ++k) {
        const double w = opening + (next - opening) * k / steps;
        reset_clearances();  // the fingers moved: no clearance carries over
        const StateFailure f = check_state(q, w, false, true);
        ++states;
        if (f.failed) {
          state_failure(f, s, index);
          return false;
        }
      }
      opening = next;
      holding = false;
      reset_clearances();  // the fingers moved
    }
    return true;
  };
  if (!gripper_actions(-1, path.position(0.0), 0.0, -1)) return;
  for (int seg = 0; seg < count; ++seg) {
    const int index = report_index[static_cast<size_t>(seg)];
    const double s_begin = seg == 0 ? 0.0 : path.waypoint_s(seg - 1);
    const double s_end = path.waypoint_s(seg);
    const bool final_segment = seg == count - 1;
    double s = s_begin;
    bool first = true;
    while (true) {
      const JointVector q = path.position(s);
      const Eigen::Vector3d tcp =
          (scene_->options().base * robot::arm_forward_kinematics(options_.model, q).tcp).translation();
      const bool allow_contact = placing && holding && final_segment && (tcp - last_tcp).norm() <= options_.place_tolerance;
      if (!(first && seg > 0)) {  // a segment's first state is the previous one's last
        const StateFailure f = check_state(q, opening, holding, allow_contact);
        ++states;
        if (f.failed) {
          state_failure(f, s, index);
          return;
        }
      }
      first = false;
      if (s >= s_end) break;
      // The next state: no body point moves more than the margin.
      double step = s_end - s;
      double speed = max_point_speed(path.derivative_bound(s, s + step), holding);
      if (speed * step > margin) {
        step = margin / speed;
        // Bounds only shrink with the interval: one refinement, kept if it holds.
        const double speed2 = max_point_speed(path.derivative_bound(s, s + step), holding);
        const double step2 = std::min(s_end - s, margin / std::max(speed2, 1e-12));
        if (step2 > step && max_point_speed(path.derivative_bound(s, s + step2), holding) * step2 <= margin) {
          step = step2;
        }
      }
      advance_clearances(path.derivative_bound(s, s + step), step);
      // Joint limits over the whole step, not only at its ends.
      JointVector lo, hi;
      path.position_range(s, s + step, &lo, &hi);
      for (int j = 0; j < kArmDof; ++j) {
        if (lo[j] < limits.lower[j] || hi[j] > limits.upper[j]) {
          StateFailure f;
          f.reason = Reason::kJointLimit;
          f.kind = ObstacleKind::kJointLimit;
          f.obstacle = joint_name(j);
          state_failure(f, s, index);
          return;
        }
      }
      s = std::min(s_end, s + step);
    }
    // Arrived: the gripper acts.
    if (!gripper_actions(seg, path.position(s_end), s_end, index)) return;
  }
  v.states_checked = states;
}

}  // namespace i2a::safety
