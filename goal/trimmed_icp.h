// Trimmed ICP with Kabsch steps: refines a rigid motion that maps `source`
// points onto the surface sampled by a set of target points (exact or coarse search).
//
// Each iteration matches every source point to its nearest target point,
// keeps the best-matching fraction of the pairs and solves for the motion
// with Kabsch (or, given target normals, a point-to-plane step). The kept fraction is either fixed or chosen per iteration by
// the fractional-ICP rule (Phillips et al. 2007): the k minimising
// rmse(k) / (k/n)^lambda over k >= min_fraction n, which adapts to unknown
// overlap and outlier rates. Pairs farther than max_distance (if > 0) are
// never kept. Deterministic: ties in the ordering fall to the lower index,
// and the thread count only splits the nearest-neighbour queries.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "goal/nearest_search.h"
#include "goal/rigid_transform.h"

namespace i2a::goal {

class TargetNormals;

struct IcpOptions {
  int max_iterations = 40;
  double fixed_fraction = 0.0;  // > 0: keep exactly this fraction
  double min_fraction = 0.25;   // lower bound for the adaptive fraction
  double lambda = 3.0;          // fractional-ICP exponent
  double max_distance = 0.0;    // metres; 0 = no cap
  // Nearest-neighbour searches stop at this distance (0 = unbounded; the
  // cap above, when set, bounds them too): pairs beyond it are dropped like
  // capped ones, and far queries cost little.
  double search_bound = 0.0;
  double stop_rotation = 1e-7;  // radians per iteration
  double stop_translation = 1e-7;  // metres per iteration
  int threads = 1;
  // Non-null: point-to-plane Gauss-Newton steps against these target
  // normals (faster, more precise convergence near the optimum); a step that
  // is ill-conditioned falls back to Kabsch.
  TargetNormals* normals = nullptr;
  // With normals: residuals to the plane through the normals' anchor
  // (TargetNormals: the centroid of a metric neighbourhood, else the point)
  // instead of through the matched point. On a noisy, densely sampled
  // target the nearest point is the one whose noise happens to lie towards
  // the query, which shrinks every residual; the centroid averages that
  // noise out.
  bool plane_centres = false;
};

struct IcpResult {
  RigidTransform transform;   // source -> target
  double rmse = 0.0;          // over the kept pairs, metres
  double kept_fraction = 0.0; // of the source points used
  int iterations = 0;
  bool converged = false;
};

// `subset` selects the source points used (nullptr = all).
IcpResult trimmed_icp(const std::vector<Eigen::Vector3d>& source, const std::vector<size_t>* subset, const NearestSearch& target,
                      const RigidTransform& initial, const IcpOptions& options);

}  // namespace i2a::goal
