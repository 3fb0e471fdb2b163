// Correspondence-free rigid registration of a source cloud onto a target
// cloud: the estimator behind T_obj and the anchor pose.
//
// 1. Hypotheses: the source's (outlier-robust) centroid is moved onto the
//    target's, with rotations from (a) the source's principal axes onto the
//    target's under each of the 24 proper axis permutations/sign flips
//    (principal axes swap or flip under partial views), (b) a near-uniform
//    deterministic grid over SO(3) (super-Fibonacci spiral) for shapes whose
//    axes say little, (c) the identity, and (d) caller-supplied guesses.
// 2. Every hypothesis gets a few trimmed-ICP iterations on coarse subsets of
//    both clouds; the best few continue to convergence; the winner is
//    polished on a finer subset against the full target (trimmed ICP with
//    Kabsch steps, see trimmed_icp.h).
// 3. Quality is measured on all source points: fitness = fraction within
//    inlier_distance of the target, rmse over those, overlap = fraction of
//    target points within twice inlier_distance of the moved source's fine
//    subset (the factor allows for the subset's sparser sampling).
// 4. If the best fitness is below min_fitness the call fails with the best
//    figures in the message: no hypothesis fits.
//
// Deterministic: no randomness; subsets are strided; `threads` only splits
// nearest-neighbour queries and hypotheses into fixed slots and, with 2 or
// more, builds the exact KD-tree on a helper thread during the coarse
// screening, so results are bit-identical for 1 and 2.
// Units are the clouds' own (metres for every metric cloud here).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "common/status.h"
#include "goal/point_cloud.h"
#include "goal/rigid_transform.h"

namespace i2a::goal {

struct RegistrationOptions {
  double inlier_distance = 0.005;  // metres; scoring threshold
  double min_fitness = 0.3;        // below: failure
  size_t quick_points = 50;        // source subset for the first look at every hypothesis
  size_t coarse_points = 200;      // source subset for hypothesis screening
  size_t mid_points = 600;         // source subset for converging and ranking survivors
  size_t fine_points = 3000;       // source subset for the final polish
  int grid_cells = 40;             // coarse nearest-neighbour grid, cells on the long axis
  int screen_iterations = 6;
  int coarse_iterations = 30;
  int refine_iterations = 12;
  int fine_iterations = 20;
  size_t screen_keep = 96;         // kept after the quick first look
  size_t keep_hypotheses = 8;      // continued after screening
  size_t refine_hypotheses = 2;    // one-sided search: refined against the exact tree (the symmetric search refines every survivor)
  // Symmetric search: the exact refinements of the survivors and probes
  // of a target of more than this many points (after the clutter filter)
  // search every second of its points, with normals of their own (0 =
  // always the whole target); the polishes and every score use the whole
  // target. A point-to-plane step needs the surface, not every sample of
  // it: on a dense target (50k points) the refinements otherwise spend
  // most of the registration on tree searches and normals of neighbouring
  // points. Halving is what issue 10's matrix checked (docs/goal.md, fifth
  // round): thinning to a quarter gave confident-and-wrong estimates.
  size_t sparse_refine_above = 16000;
  double min_fraction = 0.25;      // fractional-ICP lower bound
  // Fractional-ICP exponents: a high one while searching (keeps nearly all
  // pairs, which widens the basin of convergence: trimming lets partial
  // views slide), the usual one for the final polish (drops clutter).
  double search_lambda = 6.0;
  double polish_lambda = 3.0;
  bool try_principal_axes = true;
  bool try_identity = true;
  int rotation_grid = 128;         // SO(3) grid size, 0 = none
  bool shift_hypotheses = true;    // also start shifted along the target's axes
  // Symmetric search (default): sparse clutter leaves both clouds, the
  // source's centroid is also shifted along the source's axes, exact ranks
  // are two-sided, so that neither cloud's partial view or clutter decides
  // (issue 10). false: the one-sided search the goal stage was tuned with
  // (isolated source points dropped, target as is, ranks by the source's
  // share alone); the figures and the verdict are computed the same way.
  bool symmetric = true;
  // Sparse clutter: a point whose neighbourhood holds fewer than this share
  // of the median neighbourhood's points is left out of the fitting, in
  // both clouds (density_filter.h).
  double clutter_min_share = 0.1;
  // k of the PCA normals of the point-to-plane steps (symmetric search; the
  // one-sided one uses 8): 8 neighbours of a small object's noisy surface
  // span about the noise, and their normals biased the polish by 1-4 deg
  // (issue 10's matrix).
  int normal_neighbours = 32;
  // Symmetric search, opt-in (issue 10, sixth round: more precise, but not
  // yet safe, docs/goal.md): normal_radius > 0 fits each normal to every
  // point within this many inlier distances when the k nearest lie closer
  // (on a densely sampled small object they span less than the noise);
  // plane_centres makes the polish's residuals run to the plane through
  // that metric neighbourhood's centroid rather than through the noisy
  // nearest point. On the matrix: 25 more estimates within 1 deg / 2 mm,
  // but the both-ways gap of small objects then no longer exposes their
  // remaining error (2 confident and wrong on the second draw).
  double normal_radius = 0.0;
  bool plane_centres = false;
  // Symmetric search: the best pose turned by 90, 180, 270 deg about each of
  // the source's principal axes is refined too, so that a near-symmetric
  // twin the screening lost is found (better) or reported (comparable).
  bool probe_symmetries = true;
  // Symmetric search: the target is also polished onto the source from the
  // same pose; the estimate is the midpoint of the two, their disagreement
  // a measure of how far it can be off (RegistrationResult::both_ways_*).
  bool both_ways_polish = true;
  // Symmetric search: up to this many alternatives ranked at least
  // repolish_rank of the winner before the polish are polished as well and
  // ranked again against the polished winner (0: none).
  int repolish_alternatives = 3;
  double repolish_rank = 0.7;
  double alternative_angle_deg = 5.0;  // a candidate this far (or 5 inlier distances) from the estimate is an alternative
  bool point_to_plane = true;      // final polish with point-to-plane steps
  std::vector<RigidTransform> initial_guesses;  // extra hypotheses (source -> target)
  // Optional colours (one per point of each cloud). When given, hypotheses
  // are ranked by the fraction of source points that are both within
  // inlier_distance and within color_tolerance (RGB Euclidean, 0..441) of
  // their match: geometry alone cannot tell an object from its upside-down
  // or mirrored twin when its shape is nearly symmetric. ICP steps stay
  // purely geometric.
  const std::vector<Rgb8>* source_colors = nullptr;
  const std::vector<Rgb8>* target_colors = nullptr;
  double color_tolerance = 80.0;
  int threads = 1;
  // Verdict (judge()): ambiguous when a distinct alternative ranks at
  // least ambiguous_rank (ambiguous_soft_rank) of the best; doubtful when
  // neither cloud fits the other by doubtful_fitness, or fewer than
  // min_tightness of the points within 3 inlier distances of the other
  // cloud are within one, or (symmetric) the both-ways polishes disagree.
  double ambiguous_rank = 0.9;       // one-sided search (ranks: share within the inlier distance)
  double ambiguous_soft_rank = 0.85; // symmetric search (ranks: soft scores, which spread more)
  double doubtful_fitness = 0.5;
  double min_tightness = 0.8;
  // Symmetric search: doubtful ("imprecise") when the two one-way polishes
  // end farther apart than this, in rotation or at the source's centroid
  // (the accuracy asked of T_obj is 1 deg and 2 mm).
  double max_both_ways_angle_deg = 1.0;
  double max_both_ways_shift = 0.0015;  // metres
  // Symmetric search: doubtful ("imprecise") also when polishes from
  // distinct starts met at the winner's pose only within more than this
  // angle (or the shift above); 0 = not judged. The same limit as the
  // both-ways one: the fit then does not single out a pose to the 1 deg
  // asked (docs/goal.md, issue 10's fourth round).
  double max_polish_spread_deg = 1.0;

  // Settings for work done once per episode, off the real-time path (the
  // anchor pose, T_obj): a finer grid, more survivors and points than the
  // defaults, which are sized for the 100 ms registration budget.
  // Drops the built-in hypotheses (identity, principal axes, SO(3) grid,
  // shifts), so that only initial_guesses are tried: polishing a pose
  // chosen by evidence the registration does not see.
  void guesses_only() {
    try_identity = false;
    try_principal_axes = false;
    rotation_grid = 0;
    shift_hypotheses = false;
  }

  static RegistrationOptions thorough() {
    RegistrationOptions o;
    o.quick_points = 100;
    o.grid_cells = 64;
    o.keep_hypotheses = 12;
    o.refine_hypotheses = 4;
    o.fine_points = 4000;
    return o;
  }
};

// How far an estimate can be trusted (docs/goal.md, "Self-knowledge").
enum class RegistrationVerdict {
  kConfident,  // unique, and the fit is as tight as the overlap allows
  kAmbiguous,  // another distinct pose scores comparably (a symmetric object): see alternatives
  kDoubtful,   // unique but the fit is weak or loose for what the clouds overlap: see reasons
};
const char* verdict_name(RegistrationVerdict v);

struct RegistrationResult {
  RigidTransform transform;     // source -> target, origin convention
  RegistrationVerdict verdict = RegistrationVerdict::kConfident;
  std::vector<std::string> reasons;  // why the verdict is not kConfident, one sentence each
  double fitness = 0.0;         // fraction of source points within inlier_distance
  double rmse = 0.0;            // over those inliers, metres
  double overlap = 0.0;         // fraction of target points within 2 x inlier_distance of the moved source (fine subset)
  double reverse_fitness = 0.0; // fraction of target points within inlier_distance of the moved source (its dense points)
  double tightness = 0.0;       // of the points within 3 inlier distances of the other cloud, the share within one (both sides; symmetric search: of its surface)
  int hypotheses = 0;           // tried
  int chosen_hypothesis = -1;   // index in the order tried (source-side hypotheses first, then target-side ones)
  double color_agreement = 1.0; // fraction of inliers whose colours agree (1 when no colours given)
  // Both-ways polish: how far the target polished onto the source (from the
  // same pose) ends from the source polished onto the target, at the
  // source's centroid: rotation (radians) and shift (metres).
  double both_ways_angle = 0.0;
  double both_ways_shift = 0.0;
  // Symmetric search: how far apart polishes from distinct starts that met
  // at the winner's pose ended (rotation, radians; shift at the source's
  // centroid, metres); judged like the both-ways figures.
  double polish_spread_angle = 0.0;
  double polish_spread_shift = 0.0;
  double runner_up_fitness = 0.0;      // relative rank score of the best hypothesis ending at a different pose (1 = as good)
  double runner_up_angle = 0.0;        // its rotation distance from the winner, radians
  // Distinct poses the search also converged to (best first, at most 4),
  // each with its rank relative to the winner's; not polished. A caller
  // with evidence the clouds lack (what the goal view shows of free space)
  // can choose among near-equal ones.
  struct Alternative {
    RigidTransform transform;
    double relative_rank = 0.0;
    double angle = 0.0;  // from the winner, radians
  };
  std::vector<Alternative> alternatives;
};

Result<RegistrationResult> register_clouds(const std::vector<Eigen::Vector3d>& source, const std::vector<Eigen::Vector3d>& target,
                                           const RegistrationOptions& options);

// Sets verdict and reasons from the result's figures and alternatives
// (register_clouds calls it; callers that change the result, e.g. by
// choosing an alternative with evidence of their own, call it again).
void judge(const RegistrationOptions& options, RegistrationResult* result);

// Principal axes (columns, descending variance, right-handed) and centroid.
struct PrincipalAxes {
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();
  Eigen::Vector3d variances = Eigen::Vector3d::Zero();
};
PrincipalAxes principal_axes(const std::vector<Eigen::Vector3d>& points, const std::vector<size_t>* subset = nullptr);

// Rejects clouds that cannot be registered: too few points or (nearly) all
// on a line. `what` names the cloud in the message.
Status check_registrable(const std::vector<Eigen::Vector3d>& points, const std::string& what);

// The 24 proper rotations that permute and flip coordinate axes.
const std::vector<Eigen::Matrix3d>& axis_permutation_rotations();

// n rotations spread near-uniformly over SO(3) (Alexa, "Super-Fibonacci
// spirals", CVPR 2022); deterministic.
std::vector<Eigen::Matrix3d> so3_grid(int n);

// Indices of points that are not isolated: the distance to the k-th nearest
// neighbour within the set is at most `factor` times its median. Removes
// sparse clutter (sensor outliers) before centroids and axes are taken.
std::vector<size_t> dense_subset(const std::vector<Eigen::Vector3d>& points, const std::vector<size_t>& subset, int k, double factor);

}  // namespace i2a::goal
