// Support plane (table top) of a scene, by seeded RANSAC.
//
// Candidates are planes through three points drawn from a strided subset of
// the valid, non-far scene points (world frame); only planes whose normal is
// within max_tilt of world +z count (RLBench's world frame has z up; the
// back wall and the far plane are planes too). The plane with most inliers
// (|distance| <= inlier_distance) wins and is refit by least squares on its
// inliers. Same seed, same plane. Units: metres.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "common/status.h"
#include "goal/scene_points.h"

namespace i2a::goal {

struct Plane {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // unit, pointing up (+z side)
  double offset = 0.0;                                // n . x + offset = 0
  double signed_distance(const Eigen::Vector3d& x) const { return normal.dot(x) + offset; }
};

struct PlaneFitOptions {
  double inlier_distance = 0.005;
  double max_tilt_degrees = 20.0;
  int iterations = 300;
  size_t sample_points = 20000;
  uint64_t seed = 1;
};

struct PlaneFit {
  Plane plane;
  size_t inliers = 0;       // among the sampled points
  double inlier_fraction = 0.0;
};

Result<PlaneFit> fit_support_plane(const ScenePoints& scene, const std::vector<uint8_t>* exclude, const PlaneFitOptions& options);

}  // namespace i2a::goal
