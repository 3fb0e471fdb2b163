// Seeded registration trials on a real or synthetic cloud: the source is a
// disjoint resample of the cloud, cut to its 60 % on one side of a random
// plane (partial overlap), with 1 mm Gaussian noise, moved by a known
// random rigid motion, and padded with 30 % uniform outliers in its box
// grown 1.5x, shuffled. Shared by the robustness test and the benchmark.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Core>

#include "goal/point_cloud.h"
#include "goal/random.h"
#include "goal/rigid_transform.h"

namespace i2a::goal::testing {

struct Trial {
  std::vector<Eigen::Vector3d> source, target;
  RigidTransform truth;            // source -> target
  Eigen::Vector3d centroid;        // of the source's inlier points (source frame)
};

struct TrialOptions {
  double size = 0.25;              // longest extent of the object, metres
  double keep = 0.6;               // overlap: fraction of the resample kept
  double noise = 0.001;            // metres, per coordinate
  double outliers = 0.3;           // fraction of the final source
  double max_angle = M_PI;         // rotation magnitude drawn uniformly in [0, max_angle]
  double max_translation = 0.2;    // per axis, metres
};

// `cloud`: any units and frame; it is centred and scaled to opts.size.
inline Trial make_trial(const std::vector<Eigen::Vector3d>& cloud, uint64_t seed, const TrialOptions& opts = {}) {
  SplitMix64 rng(seed);
  const Aabb box = compute_aabb(cloud);
  const double s = opts.size / box.extent().maxCoeff();
  Trial t;
  std::vector<Eigen::Vector3d> resample;
  for (size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3d p = (cloud[i] - box.center()) * s;
    (i % 2 == 0 ? t.target : resample).push_back(p);
  }
  const Eigen::Vector3d axis(rng.normal(), rng.normal(), rng.normal());
  t.truth.R = axis_angle(axis, opts.max_angle * rng.uniform());
  t.truth.t = Eigen::Vector3d(2 * rng.uniform() - 1, 2 * rng.uniform() - 1, 2 * rng.uniform() - 1) * opts.max_translation;
  const Eigen::Vector3d view = Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()).normalized();
  std::vector<double> proj;
  for (const Eigen::Vector3d& p : resample) proj.push_back(p.dot(view));
  std::vector<double> sorted = proj;
  const size_t cut = static_cast<size_t>((1.0 - opts.keep) * static_cast<double>(sorted.size()));
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(cut), sorted.end());
  const double threshold = sorted[cut];
  const RigidTransform inv = t.truth.inverse();
  std::vector<Eigen::Vector3d> inliers;
  for (size_t i = 0; i < resample.size(); ++i) {
    if (proj[i] < threshold) continue;
    const Eigen::Vector3d n(rng.normal(), rng.normal(), rng.normal());
    inliers.push_back(inv.apply(resample[i] + opts.noise * n));
  }
  t.centroid = compute_centroid(inliers);
  t.source = inliers;
  const Aabb sb = compute_aabb(inliers);
  const size_t n_out = static_cast<size_t>(opts.outliers / (1.0 - opts.outliers) * static_cast<double>(inliers.size()));
  for (size_t i = 0; i < n_out; ++i) {
    const Eigen::Vector3d u(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5);
    t.source.push_back(sb.center() + u.cwiseProduct(1.5 * sb.extent()));
  }
  for (size_t i = t.source.size() - 1; i > 0; --i) std::swap(t.source[i], t.source[rng.below(i + 1)]);
  return t;
}

// Errors of an estimate (source -> target, origin convention) in the
// policy's convention: rotation angle, and the error in the displacement of
// the source object's centroid.
inline double rotation_error_deg(const Trial& t, const RigidTransform& est) {
  return rotation_angle_between(est.R, t.truth.R) * 180.0 / M_PI;
}
inline double centroid_error_m(const Trial& t, const RigidTransform& est) {
  return (est.apply(t.centroid) - t.truth.apply(t.centroid)).norm();
}

// A cloud with no symmetry, for runs without the shared data: three boxes of
// different sizes joined in an L with a post, each face sampled on an n x n
// grid (n = 60: 64,800 points, the density of the reconstructed clouds).
inline std::vector<Eigen::Vector3d> synthetic_object(size_t n_per_face_side = 60) {
  std::vector<Eigen::Vector3d> out;
  const auto add_box = [&](const Eigen::Vector3d& c, const Eigen::Vector3d& size) {
    for (int axis = 0; axis < 3; ++axis) {
      const int a = (axis + 1) % 3, b = (axis + 2) % 3;
      for (int side = 0; side < 2; ++side) {
        for (size_t i = 0; i < n_per_face_side; ++i) {
          for (size_t j = 0; j < n_per_face_side; ++j) {
            Eigen::Vector3d p;
            p[axis] = (side ? 0.5 : -0.5) * size[axis];
            p[a] = (static_cast<double>(i) / static_cast<double>(n_per_face_side - 1) - 0.5) * size[a];
            p[b] = (static_cast<double>(j) / static_cast<double>(n_per_face_side - 1) - 0.5) * size[b];
            out.push_back(c + p);
          }
        }
      }
    }
  };
  add_box({0.0, 0.0, 0.0}, {1.0, 0.4, 0.2});
  add_box({0.4, 0.35, 0.0}, {0.2, 0.3, 0.2});
  add_box({-0.35, 0.0, 0.3}, {0.15, 0.15, 0.4});
  return out;
}

}  // namespace i2a::goal::testing
