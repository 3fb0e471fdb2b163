// Seeded registration cases for the robustness matrix (issue 10): each case
// is one object seen twice, as two disjoint resamples of a cloud (real or
// synthetic), each side with its own partial view, noise and outliers, the
// second side moved by a known rigid motion. The same case is registered in
// both directions (first side onto the second, and back), so that any
// difference between the directions is the estimator's, not the data's.
#pragma once

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "goal/point_cloud.h"
#include "goal/random.h"
#include "goal/rigid_transform.h"

namespace i2a::goal::testing {

// What one side of a case sees of the object.
struct SideDegradation {
  double keep = 1.0;      // share of the side's resample kept on one side of a random plane (a partial view)
  double outliers = 0.0;  // share of the side's final points that are uniform clutter in its box grown 1.5x
  double noise = 0.001;   // metres, Gaussian per coordinate
};

struct CaseOptions {
  SideDegradation first, second;
  double min_size = 0.05, max_size = 0.5;       // longest extent, metres, log-uniform
  double min_angle = 0.0, max_angle = M_PI;     // rotation magnitude, uniform
  double max_translation = 0.3;                 // metres, magnitude uniform in [0, max] in a random direction
  size_t max_points_per_side = 12000;           // resample cap per side (strided), for speed
};

struct RegistrationCase {
  std::vector<Eigen::Vector3d> first, second;
  RigidTransform truth;                   // first -> second
  Eigen::Vector3d first_centroid, second_centroid;  // of each side's object points, own frame
  double size = 0.0;
};

// One direction of a case: the clouds to register and the answer.
struct Direction {
  const std::vector<Eigen::Vector3d>* source;
  const std::vector<Eigen::Vector3d>* target;
  RigidTransform truth;     // source -> target
  Eigen::Vector3d centroid; // of the source's object points
};
inline Direction forward(const RegistrationCase& c) { return {&c.first, &c.second, c.truth, c.first_centroid}; }
inline Direction backward(const RegistrationCase& c) { return {&c.second, &c.first, c.truth.inverse(), c.second_centroid}; }

namespace detail {

inline Eigen::Vector3d random_unit(SplitMix64& rng) {
  Eigen::Vector3d v(rng.normal(), rng.normal(), rng.normal());
  return v.normalized();
}

// Cuts `pts` to its `keep` share on the far side of a random plane, adds
// noise, moves it by `motion`, pads it with clutter and shuffles it. Writes
// the object points' centroid (after the motion).
inline std::vector<Eigen::Vector3d> degrade(const std::vector<Eigen::Vector3d>& pts, const SideDegradation& d, const RigidTransform& motion,
                                            SplitMix64& rng, Eigen::Vector3d* centroid) {
  const Eigen::Vector3d view = random_unit(rng);
  std::vector<double> proj(pts.size());
  for (size_t i = 0; i < pts.size(); ++i) proj[i] = pts[i].dot(view);
  double threshold = -1e300;
  if (d.keep < 1.0) {
    std::vector<double> sorted = proj;
    const size_t cut = static_cast<size_t>((1.0 - d.keep) * static_cast<double>(sorted.size()));
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(cut), sorted.end());
    threshold = sorted[cut];
  }
  std::vector<Eigen::Vector3d> out;
  for (size_t i = 0; i < pts.size(); ++i) {
    if (proj[i] < threshold) continue;
    const Eigen::Vector3d n(rng.normal(), rng.normal(), rng.normal());
    out.push_back(motion.apply(pts[i] + d.noise * n));
  }
  *centroid = compute_centroid(out);
  const Aabb box = compute_aabb(out);
  const size_t n_out = static_cast<size_t>(d.outliers / (1.0 - d.outliers) * static_cast<double>(out.size()));
  for (size_t i = 0; i < n_out; ++i) {
    const Eigen::Vector3d u(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5);
    out.push_back(box.center() + u.cwiseProduct(1.5 * box.extent()));
  }
  for (size_t i = out.size() - 1; i > 0; --i) std::swap(out[i], out[rng.below(i + 1)]);
  return out;
}

}  // namespace detail

// `cloud`: any units and frame; centred and scaled to the drawn size.
inline RegistrationCase make_case(const std::vector<Eigen::Vector3d>& cloud, uint64_t seed, const CaseOptions& o) {
  SplitMix64 rng(seed);
  RegistrationCase c;
  c.size = o.min_size * std::pow(o.max_size / o.min_size, rng.uniform());
  const Aabb box = compute_aabb(cloud);
  const double s = c.size / box.extent().maxCoeff();
  // Disjoint resamples, each capped by a stride.
  std::vector<Eigen::Vector3d> a, b;
  const size_t half = (cloud.size() + 1) / 2;
  const size_t stride = std::max<size_t>(1, (half + o.max_points_per_side - 1) / o.max_points_per_side);
  for (size_t i = 0; i < cloud.size(); ++i) {
    const size_t k = i / 2;
    if (k % stride != 0) continue;
    ((i % 2 == 0) ? a : b).push_back((cloud[i] - box.center()) * s);
  }
  const double angle = o.min_angle + (o.max_angle - o.min_angle) * rng.uniform();
  c.truth.R = axis_angle(detail::random_unit(rng), angle);
  c.truth.t = detail::random_unit(rng) * o.max_translation * rng.uniform();
  // The first side is seen in its own frame (a random pose, so that neither
  // side sits at the origin), the second in the frame `truth` moves it to.
  const RigidTransform first_pose{axis_angle(detail::random_unit(rng), M_PI * rng.uniform()), 0.2 * detail::random_unit(rng)};
  c.first = detail::degrade(a, o.first, first_pose, rng, &c.first_centroid);
  c.second = detail::degrade(b, o.second, c.truth * first_pose, rng, &c.second_centroid);
  return c;
}

// Errors of an estimate in the policy's convention: rotation angle, and the
// error in the displacement of the source object's centroid.
inline double rotation_error_deg(const Direction& d, const RigidTransform& est) {
  return rotation_angle_between(est.R, d.truth.R) * 180.0 / M_PI;
}
inline double centroid_error_m(const Direction& d, const RigidTransform& est) {
  return (est.apply(d.centroid) - d.truth.apply(d.centroid)).norm();
}

// The factors of the matrix. In each, the first side carries the factor
// (the partial, cluttered one) and the second is clean, unless both are
// named; both directions are run, so the factor sits once in the source and
// once in the target.
struct Factor {
  std::string name;
  CaseOptions options;
};

inline std::vector<Factor> matrix_factors() {
  std::vector<Factor> f;
  const SideDegradation clean{};
  const SideDegradation issue{0.8, 0.3, 0.001};  // the issue's report: 80 % view, 30 % clutter
  {
    CaseOptions o;  // the issue's cases: 15-50 cm, 10-45 deg, up to 15 cm
    o.first = issue;
    o.second = clean;
    o.min_size = 0.15;
    o.min_angle = 10.0 * M_PI / 180.0;
    o.max_angle = 45.0 * M_PI / 180.0;
    o.max_translation = 0.15;
    f.push_back({"issue: 80% view + 30% clutter", o});
  }
  {
    CaseOptions o;
    o.first = {0.6, 0.0, 0.001};
    o.second = clean;
    f.push_back({"60% partial view", o});
  }
  {
    CaseOptions o;
    o.first = {1.0, 0.3, 0.001};
    o.second = clean;
    f.push_back({"30% outliers", o});
  }
  {
    CaseOptions o;
    o.first = issue;
    o.second = clean;
    f.push_back({"80% view + 30% clutter", o});
  }
  {
    CaseOptions o;  // two different views of one object
    o.first = {0.7, 0.0, 0.001};
    o.second = {0.7, 0.0, 0.001};
    f.push_back({"both partial (two 70% views)", o});
  }
  {
    CaseOptions o;
    o.first = {1.0, 0.3, 0.001};
    o.second = {1.0, 0.3, 0.001};
    f.push_back({"30% outliers on both", o});
  }
  {
    CaseOptions o;
    o.first = {0.8, 0.3, 0.001};
    o.second = {0.8, 0.3, 0.001};
    f.push_back({"both 80% views + 30% clutter", o});
  }
  {
    CaseOptions o;
    o.first = issue;
    o.second = clean;
    o.min_size = o.max_size = 0.05;
    f.push_back({"5 cm object, 80% + 30%", o});
  }
  {
    CaseOptions o;
    o.first = issue;
    o.second = clean;
    o.min_size = o.max_size = 0.5;
    f.push_back({"50 cm object, 80% + 30%", o});
  }
  {
    CaseOptions o;
    o.first = issue;
    o.second = clean;
    o.min_angle = 150.0 * M_PI / 180.0;
    o.max_translation = 0.3;
    f.push_back({"150-180 deg, up to 30 cm", o});
  }
  return f;
}

}  // namespace i2a::goal::testing
