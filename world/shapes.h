// Primitive solids of the tabletop world, in their own local frame.
//
// Every shape stands on its local z = 0 plane, centred on the local z axis
// (the origin is the bottom centre), so an object's pose z is the height of
// the surface it rests on. Units: metres.
//
//   box      |x| <= a, |y| <= b, 0 <= z <= h        (a, b: half extents)
//   cylinder rho <= r, 0 <= z <= h                  (plates are flat cylinders)
//   cup      wall: r_in <= rho <= r, 0 <= z <= h;   floor: rho <= r, 0 <= z <= bottom
//            (open at the top: the inside is reachable from above)
//
// Three queries, all analytic, allocation-free and exact:
//   - ray_hit:   first intersection t >= 0 of origin + t * dir (dir need not
//                be unit; t is in units of dir) and the outward normal there;
//   - distance:  signed Euclidean distance (negative inside), exact inside and
//                outside for all three (the cup is a union of two solids of
//                revolution, each with an exact 2-D distance in (rho, z));
//   - surface samples (set-up only): points on the surface at a given spacing.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

namespace i2a::world {

enum class ShapeKind : uint8_t { kBox, kCylinder, kCup };

struct Shape {
  ShapeKind kind = ShapeKind::kBox;
  double a = 0.02;       // box: half extent x; cylinder/cup: outer radius
  double b = 0.02;       // box: half extent y; cup: inner radius; cylinder: unused
  double h = 0.05;       // height
  double bottom = 0.0;   // cup floor thickness

  static Shape box(double half_x, double half_y, double height) { return {ShapeKind::kBox, half_x, half_y, height, 0.0}; }
  static Shape cylinder(double radius, double height) { return {ShapeKind::kCylinder, radius, 0.0, height, 0.0}; }
  static Shape cup(double radius, double inner_radius, double height, double floor) {
    return {ShapeKind::kCup, radius, inner_radius, height, floor};
  }

  // Radius of the footprint's circumscribed circle, and of the whole solid
  // about its centre (0, 0, h/2): cheap rejection bounds.
  double footprint_radius() const;
  double bounding_radius() const;
  // Height of the surface an object placed inside (cup) or on top rests on.
  double top() const { return h; }
  double inner_floor() const { return kind == ShapeKind::kCup ? bottom : h; }
};

struct RayHit {
  double t = 0.0;
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // local frame, unit
};

std::optional<RayHit> ray_hit(const Shape& s, const Eigen::Vector3d& origin, const Eigen::Vector3d& dir);
double signed_distance(const Shape& s, const Eigen::Vector3d& p);

// Surface points (local frame) no farther than about `spacing` apart.
std::vector<Eigen::Vector3d> surface_samples(const Shape& s, double spacing);
// Points of the bottom face (z = 0): what the object stands on.
std::vector<Eigen::Vector3d> bottom_samples(const Shape& s, double spacing);

// Geometry of an oriented box given by its centre and half extents in its own
// frame, and of capsules: for the robot's bodies.
std::optional<RayHit> ray_hit_centred_box(const Eigen::Vector3d& half, const Eigen::Vector3d& origin, const Eigen::Vector3d& dir);
// dir must be unit here; t is metres along it.
std::optional<RayHit> ray_hit_capsule(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius, const Eigen::Vector3d& origin,
                                      const Eigen::Vector3d& dir);

}  // namespace i2a::world
