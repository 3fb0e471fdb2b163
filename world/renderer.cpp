#include "world/renderer.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "robot/franka_collision_model.h"
#include "world/front_camera.h"

namespace i2a::world {
namespace {

using V = Eigen::Vector3d;

const V kLight = V(0.35, 0.25, 1.0).normalized();

Rgb shade(const Rgb& c, const V& normal_world) {
  const double s = 0.45 + 0.55 * std::max(0.0, normal_world.dot(kLight));
  Rgb out;
  for (int k = 0; k < 3; ++k) out[k] = static_cast<uint8_t>(std::min(255.0, std::floor(c[k] * s + 0.5)));
  return out;
}

struct PixelRect {
  int u0 = 0, u1 = -1, v0 = 0, v1 = -1;
};

// Pixel rectangle covering the projection of a world-frame box given by its
// corners; the whole image when a corner is behind the camera.
PixelRect project_rect(const std::array<V, 8>& corners, const goal::RigidTransform& w2c, const goal::Intrinsics& k, int size) {
  PixelRect r{size, -1, size, -1};
  for (const V& w : corners) {
    const V c = w2c.apply(w);
    if (c.z() <= 1e-6) return PixelRect{0, size - 1, 0, size - 1};
    const double u = c.x() * k.fx / c.z() + k.cx, v = c.y() * k.fy / c.z() + k.cy;
    r.u0 = std::min(r.u0, static_cast<int>(std::floor(u)) - 1);
    r.u1 = std::max(r.u1, static_cast<int>(std::ceil(u)) + 1);
    r.v0 = std::min(r.v0, static_cast<int>(std::floor(v)) - 1);
    r.v1 = std::max(r.v1, static_cast<int>(std::ceil(v)) + 1);
  }
  r.u0 = std::max(r.u0, 0);
  r.v0 = std::max(r.v0, 0);
  r.u1 = std::min(r.u1, size - 1);
  r.v1 = std::min(r.v1, size - 1);
  return r;
}

std::array<V, 8> box_corners(const Eigen::Isometry3d& pose, const V& lo, const V& hi) {
  std::array<V, 8> c;
  for (int i = 0; i < 8; ++i) c[i] = pose * V((i & 1) ? hi.x() : lo.x(), (i & 2) ? hi.y() : lo.y(), (i & 4) ? hi.z() : lo.z());
  return c;
}

void write_pixel(RenderedView* view, int i, double depth, const V& xyz, const Rgb& rgb, int8_t id) {
  view->depth[i] = static_cast<float>(depth);
  for (int k = 0; k < 3; ++k) {
    view->xyz[3 * i + k] = static_cast<float>(xyz[k]);
    view->rgb[3 * i + k] = rgb[k];
  }
  view->id[i] = id;
}

}  // namespace

Rgb shade_color(const Rgb& c, const Eigen::Vector3d& normal_world) { return shade(c, normal_world); }

Result<Renderer> Renderer::create(int size, const Table& table) {
  if (size < 8 || size > 2048) return Status::error("renderer: image size " + std::to_string(size) + " outside [8, 2048]");
  Renderer r;
  r.size_ = size;
  const goal::RigidTransform c2w = front_camera_to_world();
  const goal::Intrinsics k = front_intrinsics(size);
  r.origin_ = c2w.t;
  r.w2c_ = c2w.inverse();
  r.k_ = k;
  const size_t n = static_cast<size_t>(size) * static_cast<size_t>(size);
  r.dirs_.resize(n);
  r.inv_norm_.resize(n);
  for (int v = 0; v < size; ++v) {
    for (int u = 0; u < size; ++u) {
      const V cam((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
      const size_t i = static_cast<size_t>(v) * size + u;
      r.dirs_[i] = c2w.R * cam;
      r.inv_norm_[i] = 1.0 / cam.norm();
    }
  }
  r.background_ = r.make_view();
  for (size_t i = 0; i < n; ++i) {
    const V& d = r.dirs_[i];
    if (d.z() >= 0.0) continue;  // above the horizon: nothing
    const double t_table = (table.height - r.origin_.z()) / d.z();
    const V p = r.origin_ + t_table * d;
    if (p.x() >= table.min.x() && p.x() <= table.max.x() && p.y() >= table.min.y() && p.y() <= table.max.y()) {
      write_pixel(&r.background_, static_cast<int>(i), t_table, p, shade(table.color, V::UnitZ()), kTableId);
      continue;
    }
    const double t_floor = -r.origin_.z() / d.z();
    write_pixel(&r.background_, static_cast<int>(i), t_floor, r.origin_ + t_floor * d, shade(table.floor_color, V::UnitZ()), kFloorId);
  }
  return r;
}

RenderedView Renderer::make_view() const {
  RenderedView v;
  const size_t n = static_cast<size_t>(size_) * static_cast<size_t>(size_);
  v.size = size_;
  v.rgb.assign(3 * n, 0);
  v.xyz.assign(3 * n, 0.0f);
  v.depth.assign(n, 0.0f);
  v.id.assign(n, kNothing);
  return v;
}

void Renderer::render(const Scene& scene, const RobotDrawing* robot, RenderedView* view) const {
  std::memcpy(view->rgb.data(), background_.rgb.data(), background_.rgb.size());
  std::memcpy(view->xyz.data(), background_.xyz.data(), background_.xyz.size() * sizeof(float));
  std::memcpy(view->depth.data(), background_.depth.data(), background_.depth.size() * sizeof(float));
  std::memcpy(view->id.data(), background_.id.data(), background_.id.size());
  const goal::RigidTransform& w2c = w2c_;
  const goal::Intrinsics& k = k_;
  const auto nearer = [&](int i, double depth) { return view->depth[i] == 0.0f || depth < static_cast<double>(view->depth[i]); };

  for (int o = 0; o < scene.object_count; ++o) {
    const Object& obj = scene.objects[o];
    const double fr = obj.shape.footprint_radius();
    const PixelRect rect = project_rect(box_corners(obj.pose, V(-fr, -fr, 0.0), V(fr, fr, obj.shape.h)), w2c, k, size_);
    const Eigen::Matrix3d rt = obj.pose.linear().transpose();
    const V o_local = rt * (origin_ - obj.pose.translation());
    for (int v = rect.v0; v <= rect.v1; ++v) {
      for (int u = rect.u0; u <= rect.u1; ++u) {
        const int i = v * size_ + u;
        const std::optional<RayHit> hit = ray_hit(obj.shape, o_local, rt * dirs_[i]);
        if (!hit || !nearer(i, hit->t)) continue;
        write_pixel(view, i, hit->t, origin_ + hit->t * dirs_[i], shade(obj.color, obj.pose.linear() * hit->normal), static_cast<int8_t>(o));
      }
    }
  }
  if (robot == nullptr) return;
  const robot::BodyPoses poses = robot::body_poses(robot->frames, robot->opening);
  static constexpr Rgb kWhite = {232, 232, 228}, kDark = {55, 55, 60};
  for (const robot::Capsule& c : robot::arm_capsules()) {
    const Eigen::Isometry3d pose = robot->base * poses[static_cast<int>(c.body)];
    const V a = pose * c.a, b = pose * c.b;
    const V lo = a.cwiseMin(b) - V::Constant(c.radius), hi = a.cwiseMax(b) + V::Constant(c.radius);
    const PixelRect rect = project_rect(box_corners(Eigen::Isometry3d::Identity(), lo, hi), w2c, k, size_);
    for (int v = rect.v0; v <= rect.v1; ++v) {
      for (int u = rect.u0; u <= rect.u1; ++u) {
        const int i = v * size_ + u;
        const std::optional<RayHit> hit = ray_hit_capsule(a, b, c.radius, origin_, dirs_[i] * inv_norm_[i]);
        if (!hit) continue;
        const double depth = hit->t * inv_norm_[i];
        if (!nearer(i, depth)) continue;
        write_pixel(view, i, depth, origin_ + depth * dirs_[i], shade(kWhite, hit->normal), kRobotId);
      }
    }
  }
  for (const robot::FingerBox& f : robot::finger_boxes()) {
    Eigen::Isometry3d pose = robot->base * poses[static_cast<int>(f.body)];
    pose.translation() += pose.linear() * f.center;
    const PixelRect rect = project_rect(box_corners(pose, -f.half_extent, f.half_extent), w2c, k, size_);
    const Eigen::Matrix3d rt = pose.linear().transpose();
    const V o_local = rt * (origin_ - pose.translation());
    for (int v = rect.v0; v <= rect.v1; ++v) {
      for (int u = rect.u0; u <= rect.u1; ++u) {
        const int i = v * size_ + u;
        const std::optional<RayHit> hit = ray_hit_centred_box(f.half_extent, o_local, rt * dirs_[i]);
        if (!hit || !nearer(i, hit->t)) continue;
        write_pixel(view, i, hit->t, origin_ + hit->t * dirs_[i], shade(kDark, pose.linear() * hit->normal), kRobotId);
      }
    }
  }
}

}  // namespace i2a::world
