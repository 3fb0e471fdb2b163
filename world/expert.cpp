#include "world/expert.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "robot/franka_kinematics.h"
#include "robot/franka_model.h"
#include "world/inverse_kinematics.h"

namespace i2a::world {
namespace {

using V = Eigen::Vector3d;

Eigen::Matrix3d top_down(double yaw) {
  Eigen::Matrix3d r;
  r.col(0) = V(std::cos(yaw), std::sin(yaw), 0.0);
  r.col(1) = V(std::sin(yaw), -std::cos(yaw), 0.0);
  r.col(2) = V(0.0, 0.0, -1.0);
  return r;
}

double yaw_of(const Eigen::Matrix3d& r) { return std::atan2(r(1, 0), r(0, 0)); }

std::vector<double> grasp_yaws(const Object& o) {
  const double yo = yaw_of(o.pose.linear());
  std::vector<double> yaws;
  if (o.shape.kind != ShapeKind::kBox) {
    for (int k = 0; k < 8; ++k) yaws.push_back(k * std::numbers::pi / 4);
    return yaws;
  }
  const bool square = std::abs(o.shape.a - o.shape.b) < 1e-3;
  // Close across the narrow side: the hand's y along the object's shorter axis.
  if (o.shape.a <= o.shape.b || square) {
    yaws.push_back(yo + std::numbers::pi / 2);
    yaws.push_back(yo - std::numbers::pi / 2);
  }
  if (o.shape.a > o.shape.b || square) {
    yaws.push_back(yo);
    yaws.push_back(yo + std::numbers::pi);
  }
  return yaws;
}

Eigen::Isometry3d make_pose(const Eigen::Matrix3d& r, const V& t) {
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.linear() = r;
  p.translation() = t;
  return p;
}

std::optional<robot::JointVector> reach(const ExpertOptions& options, const Eigen::Isometry3d& tcp_world, const robot::JointVector& seed) {
  return solve_ik(options.model, robot_base_pose().inverse() * tcp_world, seed, robot::kReadyPose);
}

int segment_steps(const Eigen::Isometry3d& start, const Keypose& goal, const ExpertOptions& o) {
  const double dist = (goal.position - start.translation()).norm();
  const double angle = Eigen::Quaterniond(start.linear()).angularDistance(goal.rotation);
  return std::max(1, static_cast<int>(std::ceil(std::max(dist / o.step_length, angle / o.step_angle))));
}

// Step i of n on the straight line from start to goal.
Eigen::Isometry3d segment_pose(const Eigen::Isometry3d& start, const Keypose& goal, int i, int n) {
  const double s = static_cast<double>(i) / n;
  const Eigen::Quaterniond q0(start.linear());
  return make_pose(q0.slerp(s, goal.rotation).toRotationMatrix(), (1.0 - s) * start.translation() + s * goal.position);
}

}  // namespace

Eigen::Isometry3d Keypose::pose() const { return make_pose(rotation.normalized().toRotationMatrix(), position); }

Keypose Keypose::from(const Eigen::Isometry3d& tcp, double openness) {
  Keypose k;
  k.position = tcp.translation();
  Eigen::Quaterniond q(tcp.linear());
  q.normalize();
  const bool flip = q.w() < -1e-12 || (std::abs(q.w()) <= 1e-12 && q.x() < 0.0);
  if (flip) q.coeffs() *= -1.0;
  k.rotation = q;
  k.openness = openness;
  return k;
}

std::array<float, 8> Keypose::as_vector() const {
  return {static_cast<float>(position.x()), static_cast<float>(position.y()), static_cast<float>(position.z()), static_cast<float>(rotation.x()),
          static_cast<float>(rotation.y()), static_cast<float>(rotation.z()), static_cast<float>(rotation.w()), static_cast<float>(openness)};
}

const char* keypose_name(int k) {
  static constexpr const char* kNames[kKeyposeCount] = {"pre_grasp", "grasp", "lift", "pre_place", "place", "retreat"};
  return k >= 0 && k < kKeyposeCount ? kNames[k] : "?";
}

Keypose initial_state(robot::RobotModel model) {
  (void)model;  // both models share the kinematics
  return Keypose::from(robot::forward_kinematics(robot::kReadyPose, robot_base_pose()).tcp, 1.0);
}

Eigen::Isometry3d known_t_obj(const Scene& scene) { return scene.goal_pose() * scene.objects[scene.task.action].pose.inverse(); }

Result<ExpertPlan> plan_expert(const Scene& scene, const Eigen::Isometry3d& t_obj, const ExpertOptions& options) {
  const Object& obj = scene.objects[scene.task.action];
  const double h = obj.shape.h;
  const double depth = std::min(0.018, h - 0.015);
  if (depth < 0.005) return Status::error("expert: action object is " + std::to_string(h) + " m tall, needs 0.02 m to be held");
  const double width = obj.shape.kind == ShapeKind::kBox ? 2.0 * std::min(obj.shape.a, obj.shape.b) : 2.0 * obj.shape.a;
  if (width > robot::kMaxGripperOpening - 0.01)
    return Status::error("expert: action object is " + std::to_string(width) + " m wide, the gripper spans 0.07");
  if (!t_obj.matrix().allFinite()) return Status::error("expert: T_obj is not finite");
  const V grasp_point = obj.pose * V(0.0, 0.0, h - depth);
  double highest = scene.table.height;
  for (int o = 0; o < scene.object_count; ++o) highest = std::max(highest, (scene.objects[o].pose * V(0.0, 0.0, scene.objects[o].shape.h)).z());

  // T_obj first; if no grasp works with it, T_obj composed with a turn of the
  // object about its own axis that its symmetry makes invisible (a
  // registration may return the other half-turn of a box; a cylinder's turn
  // is arbitrary: undoing it first keeps the wrist still).
  // Boxes and cylinders look the same turned upside down; a registration
  // may return that flip (the goal stage did for squat cylinders on a box's
  // top), which would ask for a grasp from below: undo it first.
  Eigen::Isometry3d upright = t_obj;
  if ((t_obj.linear() * obj.pose.linear().col(2)).z() < 0.0) {
    const Eigen::Isometry3d flip = Eigen::Translation3d(0.0, 0.0, 0.5 * h) * Eigen::AngleAxisd(std::numbers::pi, V::UnitX()) *
                                   Eigen::Translation3d(0.0, 0.0, -0.5 * h);
    upright = t_obj * obj.pose * flip * obj.pose.inverse();
  }
  std::vector<Eigen::Isometry3d> motions = {upright};
  const auto about_axis = [&](double angle) { return Eigen::Isometry3d(obj.pose * Eigen::AngleAxisd(angle, V::UnitZ()) * obj.pose.inverse()); };
  if (obj.symmetric_about_z) {
    const Eigen::Matrix3d rel = obj.pose.linear().transpose() * upright.linear() * obj.pose.linear();
    const double turn = std::atan2(rel(1, 0), rel(0, 0));
    motions.push_back(upright * about_axis(-turn));
    for (int k = 1; k < 8; ++k) motions.push_back(upright * about_axis(-turn + k * std::numbers::pi / 4));
  } else {
    for (int k = 1; k < obj.yaw_symmetry; ++k) motions.push_back(upright * about_axis(2.0 * std::numbers::pi * k / obj.yaw_symmetry));
  }
  std::optional<ExpertPlan> best;
  double best_cost = 0.0;
  for (const Eigen::Isometry3d& motion : motions) {
    if (best) break;
    for (double yaw : grasp_yaws(obj)) {
      ExpertPlan plan;
      plan.motion = motion;
      plan.grasp_yaw = yaw;
      const Eigen::Isometry3d grasp = make_pose(top_down(yaw), grasp_point);
      Eigen::Isometry3d place = motion * grasp;
      place.translation().z() += options.place_gap;
      const double lift_z = std::max(
          {highest + options.lift_clearance + (h - depth), grasp.translation().z() + options.pre_grasp_height, place.translation().z() + 0.05});
      Eigen::Isometry3d pre = grasp, lift = grasp, pre_place = place, retreat = place;
      pre.translation().z() += options.pre_grasp_height;
      lift.translation().z() = lift_z;
      pre_place.translation().z() = lift_z;
      retreat.translation().z() += options.retreat_height;
      const std::array<Eigen::Isometry3d, kKeyposeCount> poses = {pre, grasp, lift, pre_place, place, retreat};
      static constexpr double kOpen[kKeyposeCount] = {1, 0, 0, 0, 1, 1};
      robot::JointVector q = robot::kReadyPose;
      Eigen::Isometry3d at = robot::forward_kinematics(q, robot_base_pose()).tcp;
      bool ok = true;
      double cost = 0.0;
      for (int k = 0; k < kKeyposeCount && ok; ++k) {
        plan.keyposes[k] = Keypose::from(poses[k], kOpen[k]);
        const int n = segment_steps(at, plan.keyposes[k], options);
        for (int i = 1; i <= n && ok; ++i) {
          const std::optional<robot::JointVector> next = reach(options, segment_pose(at, plan.keyposes[k], i, n), q);
          if (next)
            q = *next;
          else
            ok = false;
        }
        if (!ok) break;
        at = plan.keyposes[k].pose();
        plan.joints[k] = q;
        for (int j = 0; j < robot::kArmDof; ++j) cost = std::max(cost, std::abs(q[j] - robot::kReadyPose[j]) * (j == 6 ? 1.0 : 0.5));
        // Keep the arm (the hand's capsule reaches 9 cm to the sides) clear of
        // the other objects at the keyposes near them.
        if (k == 1 || k == 4) {
          const robot::LinkFrames frames = robot::forward_kinematics(q, robot_base_pose());
          Scene moved = scene;
          if (k == 4) moved.objects[scene.task.action].pose = motion * obj.pose;
          if (arm_clearance(moved, frames, scene.task.action) < options.arm_clearance) ok = false;
        }
      }
      if (ok && (!best || cost < best_cost)) {
        best = plan;
        best_cost = cost;
      }
    }
  }
  if (!best) return Status::error("expert: no grasp of the action object has every keypose reachable (scene " + std::to_string(scene.index) + ")");
  return *best;
}

ExecutionResult execute_plan(WorldSim* world, const ExpertPlan& plan, const ExpertOptions& expert, const ExecutionOptions& options,
                             const std::function<void(int, const WorldSim&)>& observe) {
  ExecutionResult r;
  const Eigen::Isometry3d base_inv = robot_base_pose().inverse();
  double gripper_target = world->opening() > 0.5 * robot::kMaxGripperOpening ? robot::kMaxGripperOpening : 0.0;
  const auto state = [&]() { return Keypose::from(world->tcp(), gripper_target > 0.0 ? 1.0 : 0.0); };  // = gripper_state()
  robot::JointVector q = world->q();
  for (int k = 0; k < kKeyposeCount; ++k) {
    r.frame_states.push_back(state());
    if (observe) observe(k, *world);
    std::vector<Keypose> path = {r.frame_states.back()};
    const Eigen::Isometry3d start = world->tcp();
    const Keypose& goal = plan.keyposes[k];
    const int n = segment_steps(start, goal, expert);
    for (int i = 1; i <= n; ++i) {
      const std::optional<robot::JointVector> next = solve_ik(expert.model, base_inv * segment_pose(start, goal, i, n), q, robot::kReadyPose);
      if (!next) {
        r.error =
            std::string("no IK solution on the way to keypose ") + keypose_name(k) + " (step " + std::to_string(i) + " of " + std::to_string(n) + ")";
        r.steps = world->steps();
        return r;
      }
      q = *next;
      world->step(q, gripper_target, options.dt);
      path.push_back(state());
    }
    gripper_target = goal.openness > 0.5 ? robot::kMaxGripperOpening : 0.0;
    for (int i = 0; i < options.gripper_steps; ++i) {
      const GraspEvent e = world->step(q, gripper_target, options.dt);
      if (e == GraspEvent::kGrasped || !world->gripper_moving()) break;
    }
    path.back().openness = goal.openness;
    // Subsample to at most 16 states, first and last kept.
    std::vector<Keypose> sub;
    const size_t m = path.size();
    const size_t keep = std::min<size_t>(m, 16);
    for (size_t i = 0; i < keep; ++i) sub.push_back(path[keep == 1 ? 0 : i * (m - 1) / (keep - 1)]);
    r.segments.push_back(std::move(sub));
  }
  r.completed = true;
  r.steps = world->steps();
  r.failure = world->first_failure();
  const Scene& s = world->scene();
  r.final_error = pose_error(s.objects[s.task.action], s.objects[s.task.action].pose, s.goal_pose());
  r.success = r.failure.kind == FailureKind::kNone && world->held() < 0 && is_success(r.final_error);
  return r;
}

Result<Scene> generate_scene(uint64_t seed, uint64_t index, const GeneratorOptions& generator, const ExpertOptions& expert, int max_attempts) {
  std::string last = "no attempt";
  for (int attempt = 0; attempt < max_attempts; ++attempt) {
    Result<Scene> s = generate_candidate(seed, index, static_cast<uint64_t>(attempt), generator);
    if (!s.is_ok()) {
      last = s.status().message();
      continue;
    }
    // A margin over the expert's own clearance, so that a T_obj estimated a
    // fraction of a millimetre off (the goal stage's) keeps the scene feasible.
    ExpertOptions strict = expert;
    strict.arm_clearance += 0.005;
    Result<ExpertPlan> plan = plan_expert(s.value(), known_t_obj(s.value()), strict);
    if (plan.is_ok()) return s;
    last = plan.status().message();
  }
  return Status::error("scene " + std::to_string(index) + " of seed " + std::to_string(seed) + ": no feasible scene in " +
                       std::to_string(max_attempts) + " attempts (last: " + last + ")");
}

}  // namespace i2a::world
