#include "world/scene_generator.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "common/splitmix64.h"

namespace i2a::world {
namespace {

constexpr std::array<Rgb, 8> kPalette = {{
    {200, 40, 40}, {40, 170, 60}, {40, 70, 200}, {220, 200, 40},
    {230, 120, 30}, {140, 50, 170}, {40, 180, 190}, {225, 225, 225},
}};

double uniform(SplitMix64& r, double lo, double hi) { return lo + (hi - lo) * r.uniform(); }

Eigen::Isometry3d pose_at(double x, double y, double z, double yaw) {
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  p.translation() = Eigen::Vector3d(x, y, z);
  return p;
}

Object make_object(const Shape& shape, const Rgb& c) {
  Object o;
  o.shape = shape;
  o.color = c;
  o.symmetric_about_z = shape.kind != ShapeKind::kBox;
  o.yaw_symmetry = shape.kind == ShapeKind::kBox ? (std::abs(shape.a - shape.b) < 1e-9 ? 4 : 2) : 1;
  return o;
}

// An object the gripper spans (width across the fingers <= 6 cm) and can hold
// 5 mm or more below its top.
Shape graspable(SplitMix64& r, double min_height, double max_footprint) {
  const double h = uniform(r, std::max(0.045, min_height), std::max(0.045, min_height) + 0.035);
  if (r.below(2) == 0) {
    const double rad = uniform(r, 0.016, std::min(0.028, max_footprint));
    return Shape::cylinder(rad, h);
  }
  // Square, or clearly oblong: a nearly square box cannot be told from its
  // quarter turn by the goal stage's registration, nor by anyone looking.
  // At 256 px the goal stage still took a 1.3:1 box for its quarter turn
  // (3 of 100 episodes of seed 1); 1.6:1 it tells apart.
  const bool square = r.below(3) == 0;
  const double hx = square ? uniform(r, 0.015, 0.026) : uniform(r, 0.015, 0.021);
  const double hy = square ? hx : std::min(0.034, hx * uniform(r, 1.6, 2.0));
  const double s = std::min(1.0, max_footprint / std::hypot(hx, hy));
  return Shape::box(hx * s, hy * s, h);
}

Rgb jittered(SplitMix64& r, const Rgb& c) {
  Rgb out;
  for (int k = 0; k < 3; ++k) out[k] = static_cast<uint8_t>(std::clamp(static_cast<int>(c[k]) + static_cast<int>(r.below(31)) - 15, 0, 255));
  return out;
}

bool footprints_clear(const Scene& s, int upto, const Eigen::Vector2d& xy, double radius, double clearance) {
  for (int k = 0; k < upto; ++k) {
    const Eigen::Vector2d other = s.objects[k].pose.translation().head<2>();
    if ((other - xy).norm() < s.objects[k].shape.footprint_radius() + radius + clearance) return false;
  }
  return true;
}

bool in_region(const Eigen::Vector2d& xy, const GeneratorOptions& o) {
  return (xy.array() >= o.region_min.array()).all() && (xy.array() <= o.region_max.array()).all();
}

}  // namespace

uint64_t scene_stream_seed(uint64_t seed, uint64_t index, uint64_t attempt) {
  SplitMix64 h(seed);
  uint64_t x = h.next() ^ (index * 0xd1b54a32d192ed03ULL);
  SplitMix64 h2(x);
  x = h2.next() ^ (attempt * 0x8cb92ba72f3d8dd7ULL);
  SplitMix64 h3(x);
  return h3.next();
}

Result<Scene> generate_candidate(uint64_t seed, uint64_t index, uint64_t attempt, const GeneratorOptions& options) {
  SplitMix64 r(scene_stream_seed(seed, index, attempt));
  Scene s;
  s.seed = seed;
  s.index = index;
  const int families = std::clamp(options.families, 1, 3);
  // The task is drawn once per scene, not per attempt, so that families
  // rejected more often (beside: the goal must stay on the workspace) are
  // not under-represented.
  SplitMix64 task_stream(scene_stream_seed(seed, index, ~0ULL));
  s.task.family = static_cast<TaskFamily>(task_stream.below(static_cast<size_t>(families)));
  s.task.side = static_cast<Side>(task_stream.below(4));
  // Colours: distinct palette entries, jittered.
  std::array<int, kPalette.size()> order{};
  for (size_t k = 0; k < order.size(); ++k) order[k] = static_cast<int>(k);
  for (size_t k = order.size() - 1; k > 0; --k) std::swap(order[k], order[r.below(k + 1)]);

  // Anchor first (it constrains the action object), then the action object.
  Shape anchor, action;
  const double table = s.table.height;
  switch (s.task.family) {
    case TaskFamily::kOnTop:
      anchor = r.below(2) == 0 ? Shape::box(uniform(r, 0.045, 0.07), uniform(r, 0.045, 0.07), uniform(r, 0.02, 0.05))
                               : Shape::cylinder(uniform(r, 0.065, 0.09), uniform(r, 0.012, 0.02));
      action = graspable(r, 0.0, 0.035);
      break;
    case TaskFamily::kInside: {
      const double radius = uniform(r, 0.048, 0.062), depth = uniform(r, 0.03, 0.05);
      anchor = Shape::cup(radius, radius - 0.006, depth + 0.008, 0.008);
      // Fingertips (9.5 mm past the TCP, which holds the object up to 18 mm
      // below its top) stay 1 cm above the rim: height > depth + 0.0375.
      action = graspable(r, depth + 0.04, anchor.b - 0.012);
      break;
    }
    case TaskFamily::kBeside: {
      const size_t k = r.below(3);
      anchor = k == 0 ? Shape::box(uniform(r, 0.025, 0.05), uniform(r, 0.025, 0.05), uniform(r, 0.04, 0.1))
               : k == 1 ? Shape::cylinder(uniform(r, 0.025, 0.05), uniform(r, 0.04, 0.1))
                        : Shape::cup(uniform(r, 0.04, 0.055), 0.0, uniform(r, 0.05, 0.08), 0.008);
      if (anchor.kind == ShapeKind::kCup) anchor.b = anchor.a - 0.006;
      action = graspable(r, 0.0, 0.035);
      break;
    }
  }
  s.task.anchor = 0;
  s.task.action = 1;
  s.objects[0] = make_object(anchor, jittered(r, kPalette[order[0]]));
  s.objects[1] = make_object(action, jittered(r, kPalette[order[1]]));
  const int distractors = static_cast<int>(r.below(static_cast<size_t>(std::max(0, options.max_distractors) + 1)));
  s.object_count = 2 + distractors;
  for (int d = 0; d < distractors; ++d) {
    Shape shape = r.below(2) == 0 ? Shape::box(uniform(r, 0.015, 0.03), uniform(r, 0.015, 0.03), uniform(r, 0.03, 0.08))
                                  : Shape::cylinder(uniform(r, 0.015, 0.03), uniform(r, 0.03, 0.08));
    s.objects[2 + d] = make_object(shape, jittered(r, kPalette[order[2 + d]]));
  }
  // Poses: anchor, action, distractors, each clear of the ones before.
  for (int k = 0; k < s.object_count; ++k) {
    const Eigen::Vector2d xy(uniform(r, options.region_min.x(), options.region_max.x()), uniform(r, options.region_min.y(), options.region_max.y()));
    const double yaw = uniform(r, -std::numbers::pi, std::numbers::pi);
    if (!footprints_clear(s, k, xy, s.objects[k].shape.footprint_radius(), options.clearance)) {
      return Status::error("scene " + std::to_string(index) + " attempt " + std::to_string(attempt) + ": object " + std::to_string(k) + " overlaps");
    }
    s.objects[k].pose = pose_at(xy.x(), xy.y(), table, yaw);
  }
  // Goal of the action object: its world yaw changes by at most max_yaw_change.
  const Eigen::Isometry3d& ap = s.objects[0].pose;
  const double action_yaw = std::atan2(s.objects[1].pose.linear()(1, 0), s.objects[1].pose.linear()(0, 0));
  const double goal_yaw = action_yaw + uniform(r, -options.max_yaw_change, options.max_yaw_change);
  Eigen::Isometry3d goal_world;
  switch (s.task.family) {
    case TaskFamily::kOnTop: {
      const double room = std::max(0.0, (anchor.kind == ShapeKind::kBox ? std::min(anchor.a, anchor.b) : anchor.a / std::sqrt(2.0)) -
                                            action.footprint_radius() - 0.005);
      const Eigen::Vector3d local(uniform(r, -room, room), uniform(r, -room, room), anchor.top());
      const Eigen::Vector3d w = ap * local;
      goal_world = pose_at(w.x(), w.y(), w.z(), goal_yaw);
      break;
    }
    case TaskFamily::kInside: {
      const Eigen::Vector3d w = ap * Eigen::Vector3d(0.0, 0.0, anchor.inner_floor());
      goal_world = pose_at(w.x(), w.y(), w.z(), goal_yaw);
      break;
    }
    case TaskFamily::kBeside: {
      static const Eigen::Vector2d kDirs[] = {{0, 1}, {0, -1}, {1, 0}, {-1, 0}};
      const Eigen::Vector2d dir = kDirs[static_cast<int>(s.task.side)];
      const double gap = 0.045;
      const Eigen::Vector2d xy = ap.translation().head<2>() + dir * (anchor.footprint_radius() + action.footprint_radius() + gap);
      if (!in_region(xy, options)) return Status::error("scene " + std::to_string(index) + ": beside goal outside the workspace");
      goal_world = pose_at(xy.x(), xy.y(), table, goal_yaw);
      break;
    }
  }
  // The goal must be clear of everything but the anchor and the action object itself.
  for (int k = 2; k < s.object_count; ++k) {
    const Eigen::Vector2d other = s.objects[k].pose.translation().head<2>();
    if ((other - goal_world.translation().head<2>()).norm() < s.objects[k].shape.footprint_radius() + action.footprint_radius() + options.clearance) {
      return Status::error("scene " + std::to_string(index) + ": goal blocked by object " + std::to_string(k));
    }
  }
  if (s.task.family == TaskFamily::kBeside &&
      (s.objects[1].pose.translation().head<2>() - goal_world.translation().head<2>()).norm() < 2 * action.footprint_radius() + 0.01) {
    // The object would barely move: not a placing task worth demonstrating.
    return Status::error("scene " + std::to_string(index) + ": action object already at its goal");
  }
  s.task.goal_in_anchor = ap.inverse() * goal_world;
  return s;
}

}  // namespace i2a::world
