#include "world/scene.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace i2a::world {

Eigen::Isometry3d robot_base_pose() {
  Eigen::Isometry3d base = Eigen::Isometry3d::Identity();
  base.translation() = Eigen::Vector3d(-0.30, 0.0, Table{}.height);
  return base;
}

int Task::instruction_id() const {
  switch (family) {
    case TaskFamily::kOnTop: return 0;
    case TaskFamily::kInside: return 1;
    case TaskFamily::kBeside: return 2 + static_cast<int>(side);
  }
  return 0;
}

Scene Scene::goal_configuration() const {
  Scene g = *this;
  g.objects[task.action].pose = goal_pose();
  return g;
}

const char* family_name(TaskFamily f) {
  switch (f) {
    case TaskFamily::kOnTop: return "on_top";
    case TaskFamily::kInside: return "inside";
    case TaskFamily::kBeside: return "beside";
  }
  return "?";
}

const char* side_name(Side s) {
  static constexpr const char* kNames[] = {"left", "right", "front", "back"};
  return kNames[static_cast<int>(s)];
}

namespace {

std::string colour_word(const Rgb& c) {
  // The dominant channel names the colour well enough for documentation.
  const int r = c[0], g = c[1], b = c[2];
  if (r > 150 && g > 150 && b < 100) return "yellow";
  if (r >= g && r >= b) return "red";
  if (g >= r && g >= b) return "green";
  return "blue";
}

std::string shape_word(const Object& o) {
  switch (o.shape.kind) {
    case ShapeKind::kBox: return "box";
    case ShapeKind::kCylinder: return o.shape.h < 0.03 ? "plate" : "cylinder";
    case ShapeKind::kCup: return "cup";
  }
  return "object";
}

}  // namespace

std::string instruction_text(const Scene& scene) {
  const Object& a = scene.objects[scene.task.action];
  const Object& b = scene.objects[scene.task.anchor];
  const std::string what = "the " + colour_word(a.color) + " " + shape_word(a);
  const std::string where = "the " + colour_word(b.color) + " " + shape_word(b);
  switch (scene.task.family) {
    case TaskFamily::kOnTop: return "put " + what + " on top of " + where;
    case TaskFamily::kInside: return "put " + what + " into " + where;
    case TaskFamily::kBeside: {
      static constexpr const char* kWords[] = {"to the left of", "to the right of", "in front of", "behind"};
      return "put " + what + " " + kWords[static_cast<int>(scene.task.side)] + " " + where;
    }
  }
  return "";
}

PoseError pose_error(const Object& o, const Eigen::Isometry3d& actual, const Eigen::Isometry3d& goal) {
  PoseError e;
  e.position = (actual.translation() - goal.translation()).norm();
  const Eigen::Matrix3d ra = actual.linear(), rg = goal.linear();
  if (o.symmetric_about_z) {
    e.angle = std::acos(std::clamp(ra.col(2).dot(rg.col(2)), -1.0, 1.0));
    return e;
  }
  const int n = std::max(1, o.yaw_symmetry);
  e.angle = std::numbers::pi;
  for (int k = 0; k < n; ++k) {
    const Eigen::Matrix3d g = rg * Eigen::AngleAxisd(2.0 * std::numbers::pi * k / n, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Eigen::Matrix3d rel = g.transpose() * ra;
    const double c = std::clamp(0.5 * (rel.trace() - 1.0), -1.0, 1.0);
    const Eigen::Vector3d s(rel(2, 1) - rel(1, 2), rel(0, 2) - rel(2, 0), rel(1, 0) - rel(0, 1));
    e.angle = std::min(e.angle, std::atan2(0.5 * s.norm(), c));
  }
  return e;
}

}  // namespace i2a::world
