#include "world/shapes.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace i2a::world {
namespace {

using V = Eigen::Vector3d;
constexpr double kInf = std::numeric_limits<double>::infinity();

// The part of a ray inside a convex solid: [t0, t1] with the outward normal
// at the entry. Empty when t0 > t1.
struct Span {
  double t0 = -kInf, t1 = kInf;
  V n0 = V::UnitZ();
  bool empty() const { return t0 > t1; }
};

Span slab(int axis, double lo, double hi, const V& o, const V& d) {
  Span s;
  if (d[axis] == 0.0) {
    if (o[axis] < lo || o[axis] > hi) s.t0 = kInf, s.t1 = -kInf;
    return s;
  }
  const double ta = (lo - o[axis]) / d[axis], tb = (hi - o[axis]) / d[axis];
  s.t0 = std::min(ta, tb);
  s.t1 = std::max(ta, tb);
  s.n0 = V::Zero();
  s.n0[axis] = d[axis] > 0.0 ? -1.0 : 1.0;
  return s;
}

// Infinite cylinder rho <= r about the z axis.
Span infinite_cylinder(double r, const V& o, const V& d) {
  Span s;
  const double a = d.x() * d.x() + d.y() * d.y();
  const double b = o.x() * d.x() + o.y() * d.y();
  const double c = o.x() * o.x() + o.y() * o.y() - r * r;
  if (a == 0.0) {
    if (c > 0.0) s.t0 = kInf, s.t1 = -kInf;
    return s;
  }
  const double disc = b * b - a * c;
  if (disc < 0.0) {
    s.t0 = kInf, s.t1 = -kInf;
    return s;
  }
  const double root = std::sqrt(disc);
  s.t0 = (-b - root) / a;
  s.t1 = (-b + root) / a;
  const V p = o + s.t0 * d;
  s.n0 = V(p.x(), p.y(), 0.0) / r;
  return s;
}

Span intersect(const Span& x, const Span& y) {
  Span s;
  if (x.t0 >= y.t0) s.t0 = x.t0, s.n0 = x.n0;
  else s.t0 = y.t0, s.n0 = y.n0;
  s.t1 = std::min(x.t1, y.t1);
  return s;
}

// First t >= 0 inside the span (0 when the origin is inside).
std::optional<RayHit> first(const Span& s) {
  if (s.empty() || s.t1 < 0.0) return std::nullopt;
  return RayHit{std::max(s.t0, 0.0), s.n0};
}

std::optional<RayHit> nearer(const std::optional<RayHit>& x, const std::optional<RayHit>& y) {
  if (!x) return y;
  if (!y) return x;
  return x->t <= y->t ? x : y;
}

Span solid_cylinder(double r, double z0, double z1, const V& o, const V& d) { return intersect(infinite_cylinder(r, o, d), slab(2, z0, z1, o, d)); }

// Tube r_in <= rho <= r, 0 <= z <= h: the outer cylinder minus the (infinite)
// inner one, at most two pieces along the ray.
std::optional<RayHit> tube_hit(double r, double r_in, double h, const V& o, const V& d) {
  const Span outer = solid_cylinder(r, 0.0, h, o, d);
  if (outer.empty()) return std::nullopt;
  const Span inner = infinite_cylinder(r_in, o, d);
  if (inner.empty()) return first(outer);
  std::optional<RayHit> hit;
  Span before = outer;
  before.t1 = std::min(outer.t1, inner.t0);
  hit = first(before);
  Span after = outer;
  if (inner.t1 > outer.t0) {
    after.t0 = inner.t1;
    const V p = o + inner.t1 * d;
    after.n0 = -V(p.x(), p.y(), 0.0) / r_in;  // out of the wall, toward the axis
  }
  return nearer(hit, first(after));
}

double rect_distance(double qx, double qy) {
  const double ox = std::max(qx, 0.0), oy = std::max(qy, 0.0);
  return std::sqrt(ox * ox + oy * oy) + std::min(std::max(qx, qy), 0.0);
}

void ring(std::vector<V>* out, double radius, double z, double spacing) {
  if (radius <= 0.0) {
    out->emplace_back(0.0, 0.0, z);
    return;
  }
  const int n = std::max(3, static_cast<int>(std::ceil(2.0 * std::numbers::pi * radius / spacing)));
  for (int k = 0; k < n; ++k) {
    const double a = 2.0 * std::numbers::pi * k / n;
    out->emplace_back(radius * std::cos(a), radius * std::sin(a), z);
  }
}

void annulus(std::vector<V>* out, double r0, double r1, double z, double spacing) {
  const int n = std::max(1, static_cast<int>(std::ceil((r1 - r0) / spacing)));
  for (int k = 0; k <= n; ++k) ring(out, r0 + (r1 - r0) * k / n, z, spacing);
}

void side(std::vector<V>* out, double radius, double z0, double z1, double spacing) {
  const int n = std::max(1, static_cast<int>(std::ceil((z1 - z0) / spacing)));
  for (int k = 0; k <= n; ++k) ring(out, radius, z0 + (z1 - z0) * k / n, spacing);
}

// Grid on the face of the box (|x| <= a, |y| <= b, 0 <= z <= h) normal to `axis` at `value`.
void box_face(std::vector<V>* out, const Shape& s, int axis, double value, double spacing) {
  const double lo[3] = {-s.a, -s.b, 0.0}, hi[3] = {s.a, s.b, s.h};
  const int u = (axis + 1) % 3, v = (axis + 2) % 3;
  const int nu = std::max(1, static_cast<int>(std::ceil((hi[u] - lo[u]) / spacing)));
  const int nv = std::max(1, static_cast<int>(std::ceil((hi[v] - lo[v]) / spacing)));
  for (int i = 0; i <= nu; ++i) {
    for (int j = 0; j <= nv; ++j) {
      V p;
      p[axis] = value;
      p[u] = lo[u] + (hi[u] - lo[u]) * i / nu;
      p[v] = lo[v] + (hi[v] - lo[v]) * j / nv;
      out->push_back(p);
    }
  }
}

}  // namespace

double Shape::footprint_radius() const { return kind == ShapeKind::kBox ? std::hypot(a, b) : a; }

double Shape::bounding_radius() const { return std::hypot(footprint_radius(), 0.5 * h); }

std::optional<RayHit> ray_hit(const Shape& s, const V& o, const V& d) {
  switch (s.kind) {
    case ShapeKind::kBox:
      return first(intersect(intersect(slab(0, -s.a, s.a, o, d), slab(1, -s.b, s.b, o, d)), slab(2, 0.0, s.h, o, d)));
    case ShapeKind::kCylinder:
      return first(solid_cylinder(s.a, 0.0, s.h, o, d));
    case ShapeKind::kCup:
      return nearer(tube_hit(s.a, s.b, s.h, o, d), first(solid_cylinder(s.a, 0.0, s.bottom, o, d)));
  }
  return std::nullopt;
}

double signed_distance(const Shape& s, const V& p) {
  const double rho = std::hypot(p.x(), p.y());
  switch (s.kind) {
    case ShapeKind::kBox: {
      const V q(std::abs(p.x()) - s.a, std::abs(p.y()) - s.b, std::abs(p.z() - 0.5 * s.h) - 0.5 * s.h);
      const V outside = q.cwiseMax(0.0);
      return outside.norm() + std::min(q.maxCoeff(), 0.0);
    }
    case ShapeKind::kCylinder:
      return rect_distance(rho - s.a, std::abs(p.z() - 0.5 * s.h) - 0.5 * s.h);
    case ShapeKind::kCup: {
      const double wall = rect_distance(std::abs(rho - 0.5 * (s.a + s.b)) - 0.5 * (s.a - s.b), std::abs(p.z() - 0.5 * s.h) - 0.5 * s.h);
      const double floor = rect_distance(rho - s.a, std::abs(p.z() - 0.5 * s.bottom) - 0.5 * s.bottom);
      return std::min(wall, floor);
    }
  }
  return 0.0;
}

std::vector<V> surface_samples(const Shape& s, double spacing) {
  std::vector<V> out;
  switch (s.kind) {
    case ShapeKind::kBox:
      for (int axis = 0; axis < 3; ++axis) {
        const double lo[3] = {-s.a, -s.b, 0.0}, hi[3] = {s.a, s.b, s.h};
        box_face(&out, s, axis, lo[axis], spacing);
        box_face(&out, s, axis, hi[axis], spacing);
      }
      break;
    case ShapeKind::kCylinder:
      side(&out, s.a, 0.0, s.h, spacing);
      annulus(&out, 0.0, s.a, 0.0, spacing);
      annulus(&out, 0.0, s.a, s.h, spacing);
      break;
    case ShapeKind::kCup:
      side(&out, s.a, 0.0, s.h, spacing);
      side(&out, s.b, s.bottom, s.h, spacing);
      annulus(&out, s.b, s.a, s.h, spacing);
      annulus(&out, 0.0, s.a, 0.0, spacing);
      annulus(&out, 0.0, s.b, s.bottom, spacing);
      break;
  }
  return out;
}

std::vector<V> bottom_samples(const Shape& s, double spacing) {
  std::vector<V> out;
  if (s.kind == ShapeKind::kBox) {
    box_face(&out, s, 2, 0.0, spacing);
  } else {
    annulus(&out, 0.0, s.a, 0.0, spacing);
  }
  return out;
}

std::optional<RayHit> ray_hit_centred_box(const V& half, const V& o, const V& d) {
  return first(intersect(intersect(slab(0, -half.x(), half.x(), o, d), slab(1, -half.y(), half.y(), o, d)), slab(2, -half.z(), half.z(), o, d)));
}

namespace {

std::optional<RayHit> sphere_hit(const V& c, double r, const V& o, const V& d) {
  const V oc = o - c;
  const double b = oc.dot(d), cc = oc.squaredNorm() - r * r;
  const double disc = b * b - cc;
  if (disc < 0.0) return std::nullopt;
  const double t = -b - std::sqrt(disc);
  if (t < 0.0) return std::nullopt;
  return RayHit{t, (o + t * d - c) / r};
}

}  // namespace

std::optional<RayHit> ray_hit_capsule(const V& a, const V& b, double radius, const V& o, const V& d) {
  std::optional<RayHit> hit = nearer(sphere_hit(a, radius, o, d), sphere_hit(b, radius, o, d));
  const V ba = b - a;
  const double len = ba.norm();
  if (len <= 0.0) return hit;
  const V u = ba / len, oa = o - a;
  const V dp = d - d.dot(u) * u, op = oa - oa.dot(u) * u;
  const double qa = dp.squaredNorm(), qb = op.dot(dp), qc = op.squaredNorm() - radius * radius;
  const double disc = qb * qb - qa * qc;
  if (qa > 0.0 && disc >= 0.0) {
    const double t = (-qb - std::sqrt(disc)) / qa;
    const double along = (oa + t * d).dot(u);
    if (t >= 0.0 && along >= 0.0 && along <= len) {
      const V p = o + t * d;
      hit = nearer(hit, RayHit{t, (p - (a + along * u)) / radius});
    }
  }
  return hit;
}

}  // namespace i2a::world
