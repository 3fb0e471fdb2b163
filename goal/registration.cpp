#include "goal/registration.h"

#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <numeric>
#include <thread>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include "goal/density_filter.h"
#include "goal/kd_tree.h"
#include "goal/nearest_grid.h"
#include "goal/parallel_for.h"
#include "goal/point_cloud.h"
#include "goal/radius_grid.h"
#include "goal/target_normals.h"
#include "goal/trimmed_icp.h"

namespace i2a::goal {

const char* verdict_name(RegistrationVerdict v) {
  switch (v) {
    case RegistrationVerdict::kConfident: return "confident";
    case RegistrationVerdict::kAmbiguous: return "ambiguous";
    case RegistrationVerdict::kDoubtful: return "doubtful";
  }
  return "unknown";
}

const std::vector<Eigen::Matrix3d>& axis_permutation_rotations() {
  static const std::vector<Eigen::Matrix3d> kRotations = [] {
    std::vector<Eigen::Matrix3d> out;
    const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
    for (const auto& p : perms) {
      for (int s = 0; s < 8; ++s) {
        Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
        for (int r = 0; r < 3; ++r) m(r, p[r]) = (s >> r & 1) ? -1.0 : 1.0;
        if (m.determinant() > 0.0) out.push_back(m);
      }
    }
    return out;
  }();
  return kRotations;
}

std::vector<Eigen::Matrix3d> so3_grid(int n) {
  std::vector<Eigen::Matrix3d> out;
  if (n <= 0) return out;
  const double phi = std::sqrt(2.0), psi = 1.533751168755204288118041;
  out.reserve(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    const double s = i + 0.5;
    const double t = s / n;
    const double r = std::sqrt(t), rr = std::sqrt(1.0 - t);
    const double alpha = 2.0 * M_PI * s / phi, beta = 2.0 * M_PI * s / psi;
    const Eigen::Quaterniond q(rr * std::cos(beta), r * std::sin(alpha), r * std::cos(alpha), rr * std::sin(beta));
    out.push_back(q.normalized().toRotationMatrix());
  }
  return out;
}

PrincipalAxes principal_axes(const std::vector<Eigen::Vector3d>& points, const std::vector<size_t>* subset) {
  PrincipalAxes pa;
  const size_t n = subset ? subset->size() : points.size();
  if (n == 0) return pa;
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < n; ++i) c += points[subset ? (*subset)[i] : i];
  c /= static_cast<double>(n);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d d = points[subset ? (*subset)[i] : i] - c;
    cov += d * d.transpose();
  }
  cov /= static_cast<double>(n);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  // Eigen sorts ascending; flip to descending and make the frame right-handed.
  pa.centroid = c;
  for (int k = 0; k < 3; ++k) {
    pa.axes.col(k) = es.eigenvectors().col(2 - k);
    pa.variances(k) = es.eigenvalues()(2 - k);
  }
  // Sign convention: largest component positive, so the same cloud always
  // yields the same axes.
  for (int k = 0; k < 2; ++k) {
    Eigen::Index arg;
    pa.axes.col(k).cwiseAbs().maxCoeff(&arg);
    if (pa.axes(arg, k) < 0.0) pa.axes.col(k) *= -1.0;
  }
  pa.axes.col(2) = pa.axes.col(0).cross(pa.axes.col(1));
  return pa;
}

Status check_registrable(const std::vector<Eigen::Vector3d>& points, const std::string& what) {
  if (points.size() < 10) return Status::error(what + ": " + std::to_string(points.size()) + " points, need at least 10");
  const PrincipalAxes pa = principal_axes(points);
  if (!(pa.variances(0) > 0.0) || !std::isfinite(pa.variances(0))) return Status::error(what + ": all points coincide (degenerate cloud)");
  if (pa.variances(1) < 1e-8 * pa.variances(0)) {
    return Status::error(what + ": points lie on a line (degenerate cloud); the rotation about it is undetermined");
  }
  return Status::ok();
}

std::vector<size_t> dense_subset(const std::vector<Eigen::Vector3d>& points, const std::vector<size_t>& subset, int k, double factor) {
  std::vector<Eigen::Vector3d> pts(subset.size());
  for (size_t i = 0; i < subset.size(); ++i) pts[i] = points[subset[i]];
  if (pts.size() <= static_cast<size_t>(k) + 1) return subset;
  const KdTree tree(pts);
  std::vector<double> kth(pts.size());
  for (size_t i = 0; i < pts.size(); ++i) kth[i] = tree.kth_distance(pts[i], static_cast<size_t>(k) + 1);
  std::vector<double> sorted = kth;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
  const double limit = factor * sorted[sorted.size() / 2];
  std::vector<size_t> out;
  for (size_t i = 0; i < pts.size(); ++i) {
    if (kth[i] <= limit) out.push_back(subset[i]);
  }
  return out.size() >= 10 ? out : subset;
}

namespace {

// Joins a helper thread on every way out of the function (early returns).
struct JoinOnExit {
  std::thread thread;
  ~JoinOnExit() {
    if (thread.joinable()) thread.join();
  }
};

struct Metrics {
  double fitness = 0.0, rmse = 0.0;
  double color_agreement = 1.0;  // fraction of inliers whose colours match (1 without colours)
  double rank = 0.0;             // what candidates are ranked by
  double soft = 0.0;             // mean of max(0, 1 - r^2/d^2) over the points (near and alike, with colours)
};

struct ColorCheck {
  const std::vector<Rgb8>* source = nullptr;
  const std::vector<Rgb8>* target = nullptr;
  double tolerance2 = 0.0;
  bool active() const { return source != nullptr && target != nullptr; }
  bool agree(size_t s, size_t t) const {
    const Rgb8& a = (*source)[s];
    const Rgb8& b = (*target)[t];
    const double d0 = a[0] - b[0], d1 = a[1] - b[1], d2 = a[2] - b[2];
    return d0 * d0 + d1 * d1 + d2 * d2 <= tolerance2;
  }
};

// Fitness and inlier RMSE; with colours, also the fraction of inliers whose
// colours agree, and the rank becomes the fraction of points that are both
// near and alike. Serial reduction in index order.
Metrics score(const std::vector<Eigen::Vector3d>& source, const std::vector<size_t>* subset, const NearestSearch& tree,
              const RigidTransform& t, double inlier, int threads, const ColorCheck& colors = {}) {
  std::vector<size_t> idx;
  std::vector<double> d2;
  nearest_all(tree, source, subset, t.R, t.t, threads, &idx, &d2, inlier);
  const double in2 = inlier * inlier;
  size_t count = 0, alike = 0;
  double sum = 0.0, soft = 0.0;
  for (size_t i = 0; i < d2.size(); ++i) {
    if (d2[i] <= in2) {
      ++count;
      sum += d2[i];
      const bool same = colors.active() && colors.agree(subset ? (*subset)[i] : i, idx[i]);
      if (same) ++alike;
      if (same || !colors.active()) soft += 1.0 - d2[i] / in2;
    }
  }
  Metrics m;
  const double n = static_cast<double>(std::max<size_t>(d2.size(), 1));
  m.fitness = static_cast<double>(count) / n;
  m.rmse = count ? std::sqrt(sum / static_cast<double>(count)) : 0.0;
  m.soft = soft / n;
  if (colors.active()) {
    m.color_agreement = count ? static_cast<double>(alike) / static_cast<double>(count) : 0.0;
    m.rank = static_cast<double>(alike) / n;
  } else {
    m.rank = m.fitness;
  }
  return m;
}

struct Candidate {
  int id = 0;
  RigidTransform t;
  Metrics m;  // m.rank: what candidates are ranked by (two-sided once exact)
};

// Keeps, best first, up to `keep` candidates that differ from every kept one
// by more than `angle` radians or `distance` in translation: hypotheses that
// converged to the same pose would otherwise crowd out the alternatives a
// near-symmetric shape needs (a sorted list in, a sorted list out).
// Translations are compared where they matter, at the source's centroid
// (far from the origin a small turn moves t a lot).
void keep_distinct(std::vector<Candidate>* cands, size_t keep, double angle, double distance, const Eigen::Vector3d& centre) {
  std::vector<Candidate> out;
  for (const Candidate& c : *cands) {
    if (out.size() >= keep) break;
    bool distinct = true;
    for (const Candidate& o : out) {
      if (rotation_angle_between(c.t.R, o.t.R) <= angle && (c.t.apply(centre) - o.t.apply(centre)).norm() <= distance) {
        distinct = false;
        break;
      }
    }
    if (distinct) out.push_back(c);
  }
  *cands = std::move(out);
}

bool better(const Candidate& a, const Candidate& b) {
  if (a.m.rank != b.m.rank) return a.m.rank > b.m.rank;
  if (a.m.rmse != b.m.rmse) return a.m.rmse < b.m.rmse;
  return a.id < b.id;
}

}  // namespace

namespace {

std::vector<Eigen::Vector3d> gather(const std::vector<Eigen::Vector3d>& points, const std::vector<size_t>& idx) {
  std::vector<Eigen::Vector3d> out;
  out.reserve(idx.size());
  for (size_t i : idx) out.push_back(points[i]);
  return out;
}

std::vector<Rgb8> gather_colors(const std::vector<Rgb8>* colors, const std::vector<size_t>& idx) {
  std::vector<Rgb8> out;
  if (colors == nullptr) return out;
  out.reserve(idx.size());
  for (size_t i : idx) out.push_back((*colors)[i]);
  return out;
}

// Of the points of `queries` (subset) moved by `pose`, how many lie within
// 3 d and d of `other` (a RadiusGrid of radius 3 d).
void count_near(const std::vector<Eigen::Vector3d>& queries, const std::vector<size_t>& sub, const RadiusGrid& other, const RigidTransform& pose,
                double d, int threads, size_t* near3, size_t* near1) {
  std::vector<size_t> idx;
  std::vector<double> d2;
  nearest_all(other, queries, &sub, pose.R, pose.t, threads, &idx, &d2, 3.0 * d);
  for (double v : d2) {
    if (!std::isfinite(v)) continue;
    ++*near3;
    *near1 += v <= d * d ? 1 : 0;
  }
}

// Median distance from a point of the tree's cloud to its nearest other
// point (a strided sample): the cloud's sampling spacing.
double sampling_spacing(const KdTree& tree) {
  std::vector<double> nn;
  for (size_t i : stride_subsample(tree.size(), 256)) nn.push_back(tree.kth_distance(tree.points()[i], 2));
  if (nn.empty()) return 0.0;
  std::nth_element(nn.begin(), nn.begin() + static_cast<std::ptrdiff_t>(nn.size() / 2), nn.end());
  return nn[nn.size() / 2];
}

// As count_near, but near1 counts the points within d of the other
// cloud's surface: the distance to the plane fitted at the nearest point
// at most d, and the nearest point itself within d plus the other cloud's
// sampling spacing (on a cloud sampled more sparsely than d, a point on
// its surface can lie farther than d from every sample of it).
void count_near_surface(const std::vector<Eigen::Vector3d>& queries, const std::vector<size_t>& sub, const RadiusGrid& other, TargetNormals& normals,
                        double spacing, const RigidTransform& pose, double d, int threads, size_t* near3, size_t* near1) {
  std::vector<size_t> idx;
  std::vector<double> d2;
  nearest_all(other, queries, &sub, pose.R, pose.t, threads, &idx, &d2, 3.0 * d);
  std::vector<size_t> matched, which;
  for (size_t j = 0; j < d2.size(); ++j) {
    if (!std::isfinite(d2[j])) continue;
    matched.push_back(idx[j]);
    which.push_back(j);
  }
  std::vector<Eigen::Vector3d> nrm, centre;
  normals.lookup(matched, threads, &nrm, &centre);
  const double reach = d + spacing;
  for (size_t m = 0; m < matched.size(); ++m) {
    ++*near3;
    const size_t j = which[m];
    const Eigen::Vector3d p = pose.apply(queries[sub[j]]);
    const double plane = std::abs((p - centre[m]).dot(nrm[m]));
    *near1 += plane <= d && d2[j] <= reach * reach ? 1 : 0;
  }
}

}  // namespace

Result<RegistrationResult> register_clouds(const std::vector<Eigen::Vector3d>& source, const std::vector<Eigen::Vector3d>& target,
                                           const RegistrationOptions& options) {
  I2A_RETURN_IF_ERROR(check_registrable(source, "registration source"));
  I2A_RETURN_IF_ERROR(check_registrable(target, "registration target"));
  if (!(options.inlier_distance > 0.0)) return Status::error("registration: inlier_distance must be positive");
  const bool with_colors = options.source_colors != nullptr || options.target_colors != nullptr;
  if (with_colors && (options.source_colors == nullptr || options.target_colors == nullptr || options.source_colors->size() != source.size() ||
                      options.target_colors->size() != target.size())) {
    return Status::error("registration: colours must be given for both clouds, one per point");
  }
  const int threads = std::max(1, options.threads);
  // The symmetric search's refinements (issue 10; the one-sided search
  // keeps the settings the goal stage was tuned with): ranks by the soft
  // score, screening ranked two-sided, every survivor refined exactly, the
  // symmetry probes, normals from a wider neighbourhood, the both-ways
  // polish.
  const bool sym = options.symmetric;
  const int normal_k = sym ? options.normal_neighbours : 8;  // the refinements' and the polish's
  const double d = options.inlier_distance;
  const double normal_radius = sym ? options.normal_radius * d : 0.0;
  const double tol2 = options.color_tolerance * options.color_tolerance;

  // Sparse clutter (sensor outliers) leaves both clouds the same way before
  // any fitting (density_filter.h): the search must not depend on which
  // cloud is the cluttered one. Dense clutter is left to the trimming. The
  // final figures count every point of both clouds.
  DensityFilterOptions dfo;
  dfo.cell = d;
  dfo.min_share = options.clutter_min_share;
  // One-sided (the search the goal stage was tuned with): the source's
  // fine subset loses its isolated points by a k-NN test, the target is
  // used as it is.
  const bool one_sided = !options.symmetric;
  const auto all_of = [](size_t n) {
    std::vector<size_t> v;
    v.reserve(n);
    for (size_t i = 0; i < n; ++i) v.push_back(i);
    return v;
  };
  // The two clouds' filters are independent: one task each.
  std::vector<size_t> src_keep, tgt_keep;
  parallel_tasks(2, one_sided ? 1 : threads, [&](size_t k) {
    if (k == 0) src_keep = one_sided ? all_of(source.size()) : dense_points(source, dfo);
    if (k == 1) tgt_keep = one_sided ? all_of(target.size()) : dense_points(target, dfo);
  });
  const std::vector<Eigen::Vector3d> src = gather(source, src_keep);
  const std::vector<Eigen::Vector3d> tgt = gather(target, tgt_keep);
  const std::vector<Rgb8> src_rgb = gather_colors(options.source_colors, src_keep);
  const std::vector<Rgb8> tgt_rgb = gather_colors(options.target_colors, tgt_keep);
  ColorCheck colors, reverse_colors;
  if (with_colors) {
    colors = ColorCheck{&src_rgb, &tgt_rgb, tol2};
    reverse_colors = ColorCheck{&tgt_rgb, &src_rgb, tol2};
  }

  // The exact KD-tree is not needed until the screening on the coarse grid
  // is done: with two or more threads it is built on a helper thread
  // meanwhile (its build is the largest serial step). Only the schedule
  // depends on the thread count, never a result.
  std::unique_ptr<KdTree> tree_ptr;
  JoinOnExit builder;
  // With it, the exact fixed-radius grid every forward score uses (same
  // answers as the tree's bounded queries, several times faster).
  std::unique_ptr<RadiusGrid> scorer_ptr;
  // And the source's tree, grid and normal cache, for the both-ways polish.
  std::unique_ptr<KdTree> src_tree_ptr;
  std::unique_ptr<RadiusGrid> src_search_ptr;
  std::unique_ptr<TargetNormals> src_normals_ptr;
  // One normal cache of the target for every refinement and the polish (the
  // survivors touch many of the same target points): it is safe to fill
  // from several threads, and a normal is a pure function of its index, so
  // the results do not depend on the thread count (target_normals.h).
  std::unique_ptr<TargetNormals> target_normals_ptr;
  // The refinements' sparser copy of a dense target, its tree and normals
  // (symmetric search; null: they search the whole target).
  std::vector<Eigen::Vector3d> tgt_sparse;
  std::unique_ptr<KdTree> sparse_tree_ptr;
  std::unique_ptr<TargetNormals> sparse_normals_ptr;
  const auto build_exact = [&] {
    tree_ptr = std::make_unique<KdTree>(tgt);
    scorer_ptr = std::make_unique<RadiusGrid>(tgt, d, tree_ptr.get());
    target_normals_ptr = std::make_unique<TargetNormals>(*tree_ptr, normal_k, normal_radius);
    if (sym && options.sparse_refine_above > 0 && tgt.size() > options.sparse_refine_above) {
      tgt_sparse = gather(tgt, stride_subsample(tgt.size(), (tgt.size() + 1) / 2));
      sparse_tree_ptr = std::make_unique<KdTree>(tgt_sparse);
      sparse_normals_ptr = std::make_unique<TargetNormals>(*sparse_tree_ptr, normal_k, normal_radius);
    }
    if (sym && options.both_ways_polish) {
      src_tree_ptr = std::make_unique<KdTree>(src);
      src_search_ptr = std::make_unique<RadiusGrid>(src, d, src_tree_ptr.get());
      if (options.point_to_plane) src_normals_ptr = std::make_unique<TargetNormals>(*src_tree_ptr, normal_k, normal_radius);
    }
  };
  if (threads >= 2) builder.thread = std::thread(build_exact);
  const NearestGrid grid(tgt, options.grid_cells);
  // The reverse side: target points near the moved source.
  const RadiusGrid near_source(src, d);
  const std::vector<size_t> fine =
      one_sided ? dense_subset(src, stride_subsample(src.size(), options.fine_points), 4, 3.0) : stride_subsample(src.size(), options.fine_points);
  const auto pick = [&fine](size_t n) {
    std::vector<size_t> out;
    for (size_t i : stride_subsample(fine.size(), n)) out.push_back(fine[i]);
    return out;
  };
  const std::vector<size_t> mid = pick(options.mid_points);
  const std::vector<size_t> coarse = pick(options.coarse_points);
  const std::vector<size_t> tgt_fine = stride_subsample(tgt.size(), options.fine_points);
  std::vector<size_t> tgt_mid;
  for (size_t i : stride_subsample(tgt_fine.size(), options.mid_points)) tgt_mid.push_back(tgt_fine[i]);
  // The target's axes and centroid from its points that are not isolated.
  const std::vector<size_t> tgt_axes_points = one_sided ? dense_subset(tgt, stride_subsample(tgt.size(), options.mid_points), 4, 3.0) : tgt_mid;
  const double grid_inlier = d + grid.cell_size();

  // Hypotheses (source -> target), centred on the dense clouds' centroids.
  // A partial view's centroid is not the whole object's, and either cloud
  // may be the partial one: each rotation is also tried with the source
  // moved along the target's principal axes by a quarter of the target's
  // extent there, and with the source's centroid taken a quarter of the
  // source's extent along its own axes (the same hypotheses seen from the
  // target's side).
  const PrincipalAxes ps = principal_axes(src, &mid);
  const PrincipalAxes pt = principal_axes(tgt, &tgt_axes_points);
  std::vector<Eigen::Vector3d> shifts_t{Eigen::Vector3d::Zero()}, shifts_s;
  if (options.shift_hypotheses) {
    for (int k = 0; k < 3; ++k) {
      const double ht = std::sqrt(3.0 * std::max(pt.variances(k), 0.0));  // uniform-box estimate of the half extent
      const double hs = std::sqrt(3.0 * std::max(ps.variances(k), 0.0));
      for (double sgn : {-1.0, 1.0}) {
        shifts_t.push_back(sgn * 0.5 * ht * pt.axes.col(k));
        if (!one_sided) shifts_s.push_back(sgn * 0.5 * hs * ps.axes.col(k));
      }
    }
  }
  std::vector<Eigen::Matrix3d> rotations;
  if (options.try_identity) rotations.push_back(Eigen::Matrix3d::Identity());
  if (options.try_principal_axes) {
    for (const Eigen::Matrix3d& g : axis_permutation_rotations()) rotations.push_back(pt.axes * g * ps.axes.transpose());
  }
  for (const Eigen::Matrix3d& r : so3_grid(options.rotation_grid)) rotations.push_back(r);
  std::vector<RigidTransform> hyps;
  for (const Eigen::Matrix3d& r : rotations) {
    for (const Eigen::Vector3d& v : shifts_t) hyps.push_back(RigidTransform{r, pt.centroid + v - r * ps.centroid});
    for (const Eigen::Vector3d& v : shifts_s) hyps.push_back(RigidTransform{r, pt.centroid - r * (ps.centroid + v)});
  }
  for (const RigidTransform& g : options.initial_guesses) hyps.push_back(g);
  if (hyps.empty()) return Status::error("registration: no hypotheses enabled");

  // Screening on the coarse grid, parallel over hypotheses: each task writes
  // only its own slot, so the outcome does not depend on the thread count.
  IcpOptions search;
  search.max_iterations = options.screen_iterations;
  search.min_fraction = options.min_fraction;
  search.lambda = options.search_lambda;
  search.stop_rotation = 1e-5;
  search.stop_translation = 1e-6;
  search.threads = 1;
  // Two rounds: a quick look at every hypothesis with few points, then a
  // longer one for the most promising.
  std::vector<Candidate> cands(hyps.size());
  IcpOptions quick = search;
  quick.max_iterations = std::max(1, options.screen_iterations / 2);
  const std::vector<size_t> tiny = pick(std::max<size_t>(options.quick_points, 16));
  // Screening ranks are two-sided too (symmetric search): a one-sided
  // share of source points near the target rewards poses that push a
  // complete source into the target's clutter or past its partial view.
  std::unique_ptr<NearestGrid> source_grid;
  if (sym) source_grid = std::make_unique<NearestGrid>(src, options.grid_cells);
  const double src_grid_inlier = source_grid ? d + source_grid->cell_size() : 0.0;
  std::vector<size_t> tgt_tiny, tgt_coarse;
  for (size_t i : stride_subsample(tgt_fine.size(), std::max<size_t>(options.quick_points, 16))) tgt_tiny.push_back(tgt_fine[i]);
  for (size_t i : stride_subsample(tgt_fine.size(), options.coarse_points)) tgt_coarse.push_back(tgt_fine[i]);
  const auto screen_score = [&](const std::vector<size_t>& s_sub, const std::vector<size_t>& t_sub, const RigidTransform& t) {
    Metrics m = score(src, &s_sub, grid, t, grid_inlier, 1, colors);
    if (source_grid) {
      const Metrics r = score(tgt, &t_sub, *source_grid, t.inverse(), src_grid_inlier, 1, reverse_colors);
      m.rank = std::sqrt(std::max(m.rank, 0.0) * std::max(r.rank, 0.0));
    }
    return m;
  };
  parallel_tasks(hyps.size(), threads, [&](size_t h) {
    const IcpResult r = trimmed_icp(src, &tiny, grid, hyps[h], quick);
    cands[h] = {static_cast<int>(h), r.transform, screen_score(tiny, tgt_tiny, r.transform)};
  });
  std::sort(cands.begin(), cands.end(), better);
  const double nms_angle = 10.0 * M_PI / 180.0;
  keep_distinct(&cands, std::max<size_t>(1, options.screen_keep), nms_angle, 2.0 * grid_inlier, ps.centroid);
  parallel_tasks(cands.size(), threads, [&](size_t h) {
    const IcpResult r = trimmed_icp(src, &coarse, grid, cands[h].t, search);
    cands[h].t = r.transform;
    cands[h].m = screen_score(coarse, tgt_coarse, r.transform);
  });
  std::sort(cands.begin(), cands.end(), better);
  keep_distinct(&cands, std::max<size_t>(1, options.keep_hypotheses), nms_angle, 2.0 * grid_inlier, ps.centroid);

  if (builder.thread.joinable()) builder.thread.join();
  else build_exact();
  const RadiusGrid& scorer = *scorer_ptr;
  // Exact ranks are two-sided: the geometric mean of the share of source
  // points near the target and of target points near the moved source
  // (near and alike, with colours), so that neither cloud's partial view or
  // clutter decides alone.
  const auto two_sided = [&](const std::vector<size_t>& s_sub, const RigidTransform& t) {
    Metrics m = score(src, &s_sub, scorer, t, d, 1, colors);
    const Metrics r = score(tgt, &tgt_mid, near_source, t.inverse(), d, 1, reverse_colors);
    // Symmetric: the soft score (nearer counts more), so that a pose a few
    // degrees off, which still puts a small object within the inlier
    // distance, ranks below the right one.
    if (sym) m.rank = std::sqrt(std::max(m.soft, 0.0) * std::max(r.soft, 0.0));
    return m;
  };

  // Survivors converge on the grid, then are ranked exactly.
  IcpOptions converge = search;
  converge.max_iterations = options.coarse_iterations;
  parallel_tasks(cands.size(), threads, [&](size_t k) {
    const IcpResult r = trimmed_icp(src, &mid, grid, cands[k].t, converge);
    cands[k].t = r.transform;
    cands[k].m = two_sided(mid, cands[k].t);
  });
  std::sort(cands.begin(), cands.end(), better);
  keep_distinct(&cands, cands.size(), nms_angle, 2.0 * d, ps.centroid);

  // Symmetry probes: the best pose turned by 90, 180 and 270 deg about each
  // of the source's principal axes (through its centroid). A near-symmetric
  // object's twin pose can be lost in the screening (a basin crowded out by
  // its neighbours); probing it directly means a twin that scores
  // comparably is either found to be better or reported as an alternative,
  // never silently missed.
  if (sym && options.probe_symmetries && !cands.empty()) {
    const RigidTransform best = cands[0].t;
    const Eigen::Vector3d c0 = best.apply(ps.centroid);
    int id = static_cast<int>(hyps.size());
    for (int k = 0; k < 3; ++k) {
      for (double deg : {90.0, 180.0, 270.0}) {
        Candidate p;
        p.id = id++;
        p.t.R = best.R * axis_angle(ps.axes.col(k), deg * M_PI / 180.0);
        p.t.t = c0 - p.t.R * ps.centroid;
        cands.push_back(p);
      }
    }
  }

  // The best few refine against the exact tree (still searching; on a
  // dense target, every second point: sparse_refine_above), then the
  // winner is polished with the usual trimming against the whole target;
  // the distance cap keeps far clutter (and what the other cloud does not
  // show) out of the final steps. The polish searches the scorer's grid,
  // which answers every query with a point within the inlier distance
  // (most of them, near a fit) and leaves the others to the tree: the same
  // nearest points. (The refinements start farther off, where most queries
  // miss the grid: the tree alone is as fast there.)
  const size_t refine_n = std::min(cands.size(), std::max<size_t>(1, sym ? cands.size() : options.refine_hypotheses));
  IcpOptions refine = search;
  refine.max_iterations = options.refine_iterations;
  refine.search_bound = 10.0 * d;
  TargetNormals& target_normals = *target_normals_ptr;
  const KdTree& refine_tree = sparse_tree_ptr ? *sparse_tree_ptr : *tree_ptr;
  TargetNormals& refine_normals = sparse_normals_ptr ? *sparse_normals_ptr : target_normals;
  parallel_tasks(refine_n, threads, [&](size_t k) {
    IcpOptions mine = refine;
    if (options.point_to_plane) mine.normals = &refine_normals;
    const IcpResult r = trimmed_icp(src, &mid, refine_tree, cands[k].t, mine);
    cands[k].t = r.transform;
    cands[k].m = two_sided(mid, cands[k].t);
  });
  std::sort(cands.begin(), cands.begin() + static_cast<std::ptrdiff_t>(refine_n), better);
  // Refined survivors (and probes) that met at one pose count once.
  if (sym) keep_distinct(&cands, cands.size(), nms_angle, 2.0 * d, ps.centroid);
  IcpOptions polish = refine;
  polish.max_iterations = options.fine_iterations;
  polish.max_distance = 3.0 * d;
  polish.lambda = options.polish_lambda;
  polish.threads = threads;
  if (options.point_to_plane) polish.normals = &target_normals;
  polish.plane_centres = sym && options.plane_centres;
  const auto polish_pose = [&](const RigidTransform& from) {
    RigidTransform t = trimmed_icp(src, &fine, scorer, from, polish).transform;
    t.R = orthonormalize(t.R);
    return t;
  };
  const auto distinct_from = [&](const RigidTransform& a, const RigidTransform& b) {
    return rotation_angle_between(a.R, b.R) > options.alternative_angle_deg * M_PI / 180.0 || (a.apply(ps.centroid) - b.apply(ps.centroid)).norm() > 5.0 * d;
  };
  // The one-sided search measures its alternatives from the unpolished
  // winner (the goal stage was tuned so).
  RigidTransform winner = polish_pose(cands[0].t);
  double polish_spread_angle = 0.0, polish_spread_shift = 0.0;
  if (sym) cands[0].t = winner;
  // Symmetric search: alternatives that rank comparably before the polish
  // are polished too and every polished pose is ranked again on the fine
  // subsets, polished against polished. An alternative a few degrees off
  // on a small object ranks close to the unpolished winner; polished, it
  // either meets the winner (the same pose, dropped), falls behind (not
  // comparable), or stays comparable (a real ambiguity) or wins.
  if (sym && options.repolish_alternatives > 0 && cands.size() > 1) {
    const auto fine_rank = [&](const RigidTransform& t) {
      const Metrics a = score(src, &fine, scorer, t, d, threads, colors);
      const Metrics b = score(tgt, &tgt_fine, near_source, t.inverse(), d, threads, reverse_colors);
      return std::sqrt(std::max(a.soft, 0.0) * std::max(b.soft, 0.0));
    };
    const double old_best = std::max(cands[0].m.rank, 1e-12);
    const double new_best = fine_rank(cands[0].t);
    std::vector<int> polished_ids{cands[0].id};
    for (size_t k = 1; k < cands.size(); ++k) {
      const double rel = cands[k].m.rank / old_best;
      // Unpolished: its standing before the polish. Polished: it keeps that
      // standing if it was higher (a polish that slides a symmetric twin
      // off its fit must not hide it); only meeting the winner retires it.
      cands[k].m.rank = rel * new_best;
      if (static_cast<int>(polished_ids.size()) <= options.repolish_alternatives && rel >= options.repolish_rank && distinct_from(cands[k].t, cands[0].t)) {
        cands[k].t = polish_pose(cands[k].t);
        cands[k].m.rank = std::max(cands[k].m.rank, fine_rank(cands[k].t));
        polished_ids.push_back(cands[k].id);
      }
    }
    cands[0].m.rank = new_best;
    // A polished alternative that met the winner is the winner's basin: it
    // is dropped whatever it scores (within that basin the winner's own
    // polish decides, not which start scored a hair higher), and how far
    // apart the two ended is recorded (how finely the fit fixes the pose).
    std::vector<Candidate> kept{cands[0]};
    for (size_t k = 1; k < cands.size(); ++k) {
      const bool polished = std::find(polished_ids.begin(), polished_ids.end(), cands[k].id) != polished_ids.end();
      const double ang = rotation_angle_between(cands[k].t.R, cands[0].t.R);
      const double dt = (cands[k].t.apply(ps.centroid) - cands[0].t.apply(ps.centroid)).norm();
      if (polished && ang <= nms_angle && dt <= 2.0 * d) {
        polish_spread_angle = std::max(polish_spread_angle, ang);
        polish_spread_shift = std::max(polish_spread_shift, dt);
        continue;
      }
      kept.push_back(cands[k]);
    }
    cands = std::move(kept);
    std::sort(cands.begin(), cands.end(), better);
    keep_distinct(&cands, cands.size(), nms_angle, 2.0 * d, ps.centroid);
    winner = cands[0].t;
  }

  RegistrationResult out;
  out.transform = winner;
  out.polish_spread_angle = polish_spread_angle;
  out.polish_spread_shift = polish_spread_shift;
  // Both-ways polish (symmetric search): the target polished onto the
  // source from the same pose. Each one-way polish is biased by what its
  // own side lacks (a partial view's edge, noisy normals on a small
  // object); the two biases differ, so their disagreement measures how far
  // the estimate can be off, and their midpoint cancels the part they share
  // in opposite signs.
  if (sym && options.both_ways_polish) {
    IcpOptions back = polish;
    back.normals = src_normals_ptr.get();
    const IcpResult rev = trimmed_icp(tgt, &tgt_fine, *src_search_ptr, out.transform.inverse(), back);
    const RigidTransform b = rev.transform.inverse();
    const Eigen::Vector3d c = ps.centroid;
    out.both_ways_angle = rotation_angle_between(b.R, out.transform.R);
    out.both_ways_shift = (b.apply(c) - out.transform.apply(c)).norm();
    const Eigen::Quaterniond qa(out.transform.R), qb(b.R);
    RigidTransform mid_pose;
    mid_pose.R = orthonormalize(qa.slerp(0.5, qb).toRotationMatrix());
    mid_pose.t = 0.5 * (out.transform.apply(c) + b.apply(c)) - mid_pose.R * c;
    out.transform = mid_pose;
  }
  out.hypotheses = static_cast<int>(hyps.size());
  out.chosen_hypothesis = cands[0].id;
  // Final figures over every point of both clouds, clutter included.
  {
    ColorCheck all;
    if (with_colors) all = ColorCheck{options.source_colors, &tgt_rgb, tol2};
    const Metrics full = score(source, nullptr, scorer, out.transform, d, threads, all);
    out.fitness = full.fitness;
    out.rmse = full.rmse;
    out.color_agreement = full.color_agreement;
    out.reverse_fitness = score(target, nullptr, near_source, out.transform.inverse(), d, threads).fitness;
  }
  for (size_t k = 1; k < cands.size(); ++k) {
    const double ang = rotation_angle_between(cands[k].t.R, cands[0].t.R);
    const double dt = (cands[k].t.apply(ps.centroid) - cands[0].t.apply(ps.centroid)).norm();
    if (ang > options.alternative_angle_deg * M_PI / 180.0 || dt > 5.0 * d) {
      const double rel = cands[k].m.rank / std::max(cands[0].m.rank, 1e-12);
      if (out.alternatives.empty()) {
        out.runner_up_fitness = rel;
        out.runner_up_angle = ang;
      }
      out.alternatives.push_back({cands[k].t, rel, ang});
      if (out.alternatives.size() >= 4) break;
    }
  }
  // Overlap: fraction of target points (strided subset) with a point of the
  // moved source (its fine subset) within twice inlier_distance; the factor
  // allows for the subset's sparser sampling.
  {
    std::vector<Eigen::Vector3d> moved(fine.size());
    for (size_t i = 0; i < fine.size(); ++i) moved[i] = out.transform.apply(src[fine[i]]);
    const RadiusGrid src_grid(moved, 2.0 * d);
    const std::vector<size_t> target_sub = stride_subsample(target.size(), options.fine_points);
    std::vector<size_t> idx;
    std::vector<double> d2;
    nearest_all(src_grid, target, &target_sub, Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero(), threads, &idx, &d2, 2.0 * d);
    size_t count = 0;
    for (double v : d2) count += v <= 4.0 * d * d ? 1 : 0;
    out.overlap = d2.empty() ? 0.0 : static_cast<double>(count) / static_cast<double>(d2.size());
  }
  // Tightness: of the points within 3 d of the other cloud (what the overlap
  // lets fit), the share within d, both sides on their fine subsets. A
  // right pose puts nearly all of them within d; a pose that merely crosses
  // the other surface, or clouds of different shapes, leave many between d
  // and 3 d. Symmetric search: within d of the other cloud's *surface* (the
  // plane at the nearest point, that point within d plus the cloud's
  // sampling spacing): a right pose of a cloud sampled more sparsely than d
  // (a 50 cm object, 12k points) puts many points farther than d from every
  // sample of the other side, which called three in four right 50 cm
  // estimates "loose" (issue 10, sixth round). The one-sided search keeps
  // the distance to the nearest point (the goal stage was tuned with it).
  {
    const RadiusGrid wide_target(tgt, 3.0 * d), wide_source(src, 3.0 * d);
    size_t s3 = 0, s1 = 0, t3 = 0, t1 = 0;
    if (src_normals_ptr) {
      count_near_surface(src, fine, wide_target, target_normals, sampling_spacing(*tree_ptr), out.transform, d, threads, &s3, &s1);
      count_near_surface(tgt, tgt_fine, wide_source, *src_normals_ptr, sampling_spacing(*src_tree_ptr), out.transform.inverse(), d, threads, &t3,
                         &t1);
    } else {
      count_near(src, fine, wide_target, out.transform, d, threads, &s3, &s1);
      count_near(tgt, tgt_fine, wide_source, out.transform.inverse(), d, threads, &t3, &t1);
    }
    out.tightness = s3 + t3 ? static_cast<double>(s1 + t1) / static_cast<double>(s3 + t3) : 0.0;
  }
  // Nothing fits when neither cloud fits the other (one-sided: when the
  // source does not).
  if ((one_sided ? out.fitness : std::max(out.fitness, out.reverse_fitness)) < options.min_fitness) {
    char buf[360];
    std::snprintf(buf, sizeof buf,
                  "registration: no hypothesis fits (best of %d: %.3f of the source and %.3f of the target within %.4g of the other, both < %.3f; rmse "
                  "%.4g); the clouds do not overlap enough or differ in scale",
                  out.hypotheses, out.fitness, out.reverse_fitness, d, options.min_fitness, out.rmse);
    return Status::error(buf);
  }
  judge(options, &out);
  return out;
}

void judge(const RegistrationOptions& options, RegistrationResult* r) {
  char buf[360];
  r->reasons.clear();
  r->verdict = RegistrationVerdict::kConfident;
  const double comparable = options.symmetric ? options.ambiguous_soft_rank : options.ambiguous_rank;
  for (const RegistrationResult::Alternative& a : r->alternatives) {
    if (a.relative_rank < comparable) continue;
    std::snprintf(buf, sizeof buf, "ambiguous: a pose %.1f deg away scores %.2f of the best (at least %.2f): the shapes look alike there (a symmetry)",
                  a.angle * 180.0 / M_PI, a.relative_rank, comparable);
    r->reasons.emplace_back(buf);
    r->verdict = RegistrationVerdict::kAmbiguous;
    break;
  }
  const bool weak = std::max(r->fitness, r->reverse_fitness) < options.doubtful_fitness;
  const bool loose = r->tightness < options.min_tightness;
  if (weak) {
    std::snprintf(buf, sizeof buf, "doubtful: weak fit, %.0f %% of the source and %.0f %% of the target lie within %.4g of the other (both below %.0f %%)",
                  100.0 * r->fitness, 100.0 * r->reverse_fitness, options.inlier_distance, 100.0 * options.doubtful_fitness);
    r->reasons.emplace_back(buf);
  }
  if (loose) {
    std::snprintf(buf, sizeof buf,
                  "doubtful: loose fit, of the points within %.4g of the other cloud only %.0f %% are within %.4g (below %.0f %%): the pose is off or the "
                  "shapes differ",
                  3.0 * options.inlier_distance, 100.0 * r->tightness, options.inlier_distance, 100.0 * options.min_tightness);
    r->reasons.emplace_back(buf);
  }
  const double max_angle = options.max_both_ways_angle_deg * M_PI / 180.0;
  const bool imprecise = options.symmetric && options.both_ways_polish && (r->both_ways_angle > max_angle || r->both_ways_shift > options.max_both_ways_shift);
  const bool spread = options.symmetric && options.max_polish_spread_deg > 0.0 &&
                      (r->polish_spread_angle > options.max_polish_spread_deg * M_PI / 180.0 || r->polish_spread_shift > options.max_both_ways_shift);
  if (spread) {
    std::snprintf(buf, sizeof buf,
                  "doubtful: imprecise, polished from distinct starts the estimates meet only within %.2f deg and %.2f mm (limits %.2f deg, %.2f mm): "
                  "the fit does not single out one pose that finely",
                  r->polish_spread_angle * 180.0 / M_PI, 1000.0 * r->polish_spread_shift, options.max_polish_spread_deg, 1000.0 * options.max_both_ways_shift);
    r->reasons.emplace_back(buf);
  }
  if (imprecise) {
    std::snprintf(buf, sizeof buf,
                  "doubtful: imprecise, polished each way the estimates differ by %.2f deg and %.2f mm (limits %.2f deg, %.2f mm): the clouds do not "
                  "pin the pose down that finely",
                  r->both_ways_angle * 180.0 / M_PI, 1000.0 * r->both_ways_shift, options.max_both_ways_angle_deg, 1000.0 * options.max_both_ways_shift);
    r->reasons.emplace_back(buf);
  }
  if ((weak || loose || imprecise || spread) && r->verdict == RegistrationVerdict::kConfident) r->verdict = RegistrationVerdict::kDoubtful;
}

}  // namespace i2a::goal
