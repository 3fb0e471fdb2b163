#include "goal/anchor_pose_estimation.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include <opencv2/imgproc.hpp>

#include "goal/colour_histogram.h"
#include "goal/kd_tree.h"

namespace i2a::goal {
namespace {

struct Score {
  double f = 0.0, precision = 0.0, recall = 0.0;
};

// Precision: share of the posed model's z-buffered pixels (quarter
// resolution) that fall on the anchor mask.
double silhouette_precision(const std::vector<Eigen::Vector3d>& model, const RigidTransform& pose, const cv::Mat& mask, const Intrinsics& k) {
  const int w = std::max(1, mask.cols / 4), h = std::max(1, mask.rows / 4);
  const Intrinsics kq = k.scaled(0.25);
  std::vector<double> zbuf(static_cast<size_t>(w) * static_cast<size_t>(h), std::numeric_limits<double>::infinity());
  // A quarter-resolution cell is on the mask if any of its pixels is (the
  // mask holds 0/1: averaging would round partly covered cells to 0 and
  // favour models smaller than the anchor).
  cv::Mat small;
  cv::resize(mask * 255, small, cv::Size(w, h), 0, 0, cv::INTER_AREA);
  std::vector<uint8_t> hit(zbuf.size(), 0);
  for (const Eigen::Vector3d& m : model) {
    const Eigen::Vector3d q = pose.apply(m);
    const auto px = kq.project(q, w, h);
    if (!px) continue;
    const size_t i = static_cast<size_t>(px->y()) * static_cast<size_t>(w) + static_cast<size_t>(px->x());
    if (q.z() < zbuf[i]) zbuf[i] = q.z();
    hit[i] = 1;
  }
  size_t on = 0, all = 0;
  for (size_t i = 0; i < hit.size(); ++i) {
    if (!hit[i]) continue;
    ++all;
    on += small.data[i] > 0 ? 1 : 0;
  }
  return all ? static_cast<double>(on) / static_cast<double>(all) : 0.0;
}

// Fraction of `source` points within `d` of `target` after `t`.
double fraction_within(const std::vector<Eigen::Vector3d>& source, const std::vector<Eigen::Vector3d>& target, const RigidTransform& t, double d) {
  const KdTree tree(target);
  size_t in = 0;
  for (const Eigen::Vector3d& p : source) {
    size_t idx;
    double d2;
    in += tree.nearest_within(t.apply(p), d * d, &idx, &d2) ? 1 : 0;
  }
  return source.empty() ? 0.0 : static_cast<double>(in) / static_cast<double>(source.size());
}

}  // namespace

std::vector<uint8_t> anchor_colored(const std::vector<Rgb8>& observed_rgb, const std::vector<Rgb8>& cloud_rgb, double min_bin_fraction) {
  const SmoothedHistogram ho(observed_rgb), hc(cloud_rgb);
  // A colour is the anchor's when the anchor shows it at least as often as
  // the foreground does: a colour the anchor has only a little of (white
  // keys on a red phone) but the foreground has a lot of (the white
  // handset) belongs to the action object.
  std::vector<uint8_t> out(cloud_rgb.size());
  for (size_t i = 0; i < cloud_rgb.size(); ++i) {
    const double o = ho.share(cloud_rgb[i]);
    out[i] = o >= min_bin_fraction && o >= hc.share(cloud_rgb[i]) ? 1 : 0;
  }
  return out;
}

Result<AnchorPoseEstimate> estimate_anchor_pose(const std::vector<Eigen::Vector3d>& observed, const std::vector<Rgb8>& observed_rgb,
                                                const PointCloud& centred_cloud, double release_scale, const cv::Mat& anchor_mask,
                                                const Intrinsics& k, const AnchorPoseOptions& options) {
  AnchorPoseEstimate est;
  est.release_scale = release_scale;
  est.anchor_part = anchor_colored(observed_rgb, centred_cloud.colors, options.min_bin_fraction);
  std::vector<Eigen::Vector3d> part;
  std::vector<Rgb8> part_rgb;
  for (size_t i = 0; i < centred_cloud.size(); ++i) {
    if (est.anchor_part[i]) {
      part.push_back(centred_cloud.points[i]);
      part_rgb.push_back(centred_cloud.colors[i]);
    }
  }
  est.used_color_part = static_cast<double>(part.size()) >= options.min_part_fraction * static_cast<double>(centred_cloud.size()) && part.size() >= 100;
  if (!est.used_color_part) {
    part = centred_cloud.points;
    part_rgb = centred_cloud.colors;
    std::fill(est.anchor_part.begin(), est.anchor_part.end(), 1);
  }
  est.anchor_part_points = part.size();

  // The best pose so far seeds the next scale's registration (moved so that
  // the observed anchor's centroid lands where the rescaled model puts it),
  // so that a coarser search at one scale cannot lose a pose found at another.
  const Eigen::Vector3d obs_centroid = compute_centroid(observed);
  bool have_best = false;
  RigidTransform best_pose;
  double best_pose_scale = 0.0, best_pose_f = -1.0;
  bool seed_only = false;
  double observed_low = 0.0;  // register from the seed pose alone (the support check)
  const auto run = [&](double scale, bool fast) -> Result<RegistrationResult> {
    std::vector<Eigen::Vector3d> scaled(part.size());
    for (size_t i = 0; i < part.size(); ++i) scaled[i] = part[i] * scale;
    // Off the real-time path: more thorough than the defaults.
    RegistrationOptions ro = RegistrationOptions::thorough();
    ro.symmetric = false;  // tuned on the seven tasks; the symmetric search breaks five of them (docs/goal.md)
    if (have_best) {
      const Eigen::Vector3d lands = best_pose.apply(obs_centroid) * (scale / best_pose_scale);
      ro.initial_guesses.push_back(RigidTransform{best_pose.R, lands - best_pose.R * obs_centroid});
    }
    ro.inlier_distance = options.inlier_distance;
    ro.threads = options.threads;
    ro.min_fitness = 0.0;
    ro.source_colors = &observed_rgb;
    ro.target_colors = &part_rgb;
    ro.color_tolerance = options.color_tolerance;
    if (fast) {
      ro.rotation_grid = 64;
      ro.fine_points = 1500;
      ro.fine_iterations = 10;
    }
    if (seed_only) ro.guesses_only();
    return register_clouds(observed, scaled, ro);
  };
  const auto evaluate = [&](double scale, bool fast, RegistrationResult* fit) -> Score {
    Score s;
    Result<RegistrationResult> r = run(scale, fast);
    if (!r.is_ok()) return s;
    *fit = r.value();
    std::vector<Eigen::Vector3d> scaled(part.size());
    for (size_t i = 0; i < part.size(); ++i) scaled[i] = part[i] * scale;
    // Recall below the registration threshold: a slightly wrong scale still
    // fits most points within the threshold, fewer within 3/4 of it.
    s.recall = fraction_within(observed, scaled, r.value().transform, options.recall_fraction * options.inlier_distance);
    s.precision = silhouette_precision(scaled, r.value().transform.inverse(), anchor_mask, k);
    s.f = s.precision + s.recall > 0.0 ? 2.0 * s.precision * s.recall / (s.precision + s.recall) : 0.0;
    if (s.f > best_pose_f) {
      best_pose_f = s.f;
      best_pose = r.value().transform;
      best_pose_scale = scale;
      have_best = true;
    }
    return s;
  };

  double best_scale = release_scale;
  RegistrationResult fit;
  Score best;
  if (options.search_scale) {
    // Coarse: every other quarter-octave step with fast settings.
    int best_k = 0;
    double best_f = -1.0;
    for (int kk = -8; kk <= 8; kk += 2) {
      const double scale = release_scale * std::pow(2.0, kk / 4.0);
      RegistrationResult f;
      const Score sc = evaluate(scale, true, &f);
      est.sweep.emplace_back(scale, sc.f);
      if (sc.f > best_f) {
        best_f = sc.f;
        best_k = kk;
      }
    }
    // Fine: the best step and its neighbours with full settings, each seeded
    // with the best pose found so far; the best F wins.
    best.f = -1.0;
    for (int kk : {best_k, best_k - 1, best_k + 1, best_k}) {
      const double scale = release_scale * std::pow(2.0, kk / 4.0);
      RegistrationResult f;
      const Score sc = evaluate(scale, false, &f);
      est.sweep.emplace_back(scale, sc.f);
      if (sc.f > best.f) {
        best = sc;
        best_scale = scale;
        fit = f;
      }
    }
  } else {
    best = evaluate(best_scale, false, &fit);
  }
  const Score& s = best;
  if (!fit.transform.R.allFinite() || s.recall < options.min_fitness) {
    char buf[200];
    std::snprintf(buf, sizeof buf, "anchor pose: no pose fits: best scale %.4g gives inlier fraction %.3f (< %.2f) within %.3g m", best_scale,
                  s.recall, options.min_fitness, options.inlier_distance);
    return Status::error(buf);
  }
  const auto finish = [&](const RegistrationResult& chosen, const Score& score) {
    est.scale = best_scale;
    est.fit = chosen;
    est.pose = chosen.transform.inverse();
    est.f_score = score.f;
    est.precision = score.precision;
    est.recall = score.recall;
    return est;
  };
  // Support check: the posed foreground should stand where the observed
  // anchor stands. A nearly symmetric anchor (a cup) fits its observation
  // upside down too, slid along its axis; then either the foreground sinks
  // into the table, or the anchor part floats above the observed anchor's
  // lowest points (stack_cups: 3.6 cm, the imagined blue cup under the red
  // one). Heights are along the table's normal; "lowest" is the 1st
  // percentile, robust to stray points.
  const auto below = [&](const RigidTransform& pose) {
    size_t n = 0;
    for (const Eigen::Vector3d& m : centred_cloud.points) {
      n += options.support_camera->signed_distance(pose.apply(m * best_scale)) < -options.support_margin ? 1 : 0;
    }
    return static_cast<double>(n) / static_cast<double>(std::max<size_t>(centred_cloud.size(), 1));
  };
  const auto low_height = [&](std::vector<double> h) {
    const size_t at = h.size() / 100;
    std::nth_element(h.begin(), h.begin() + static_cast<std::ptrdiff_t>(at), h.end());
    return h[at];
  };
  const auto lift = [&](const RigidTransform& pose) {
    std::vector<double> hm(part.size());
    for (size_t i = 0; i < part.size(); ++i) hm[i] = options.support_camera->signed_distance(pose.apply(part[i] * best_scale));
    return low_height(std::move(hm)) - observed_low;
  };
  if (options.support_camera) {
    std::vector<double> ho(observed.size());
    for (size_t i = 0; i < observed.size(); ++i) ho[i] = options.support_camera->signed_distance(observed[i]);
    observed_low = low_height(std::move(ho));
    est.below_support = below(fit.transform.inverse());
    est.lift = lift(fit.transform.inverse());
  }
  const auto improves = [&](double b, double l) {
    if (b > est.below_support + 0.02 || l > options.support_max_lift) return false;
    return (est.below_support > options.support_min_gain && b <= est.below_support - options.support_min_gain) ||
           (est.lift > options.support_max_lift && l <= 0.5 * options.support_max_lift);
  };
  if (options.support_camera && (est.below_support > options.support_min_gain || est.lift > options.support_max_lift)) {
    for (const RegistrationResult::Alternative& alt : fit.alternatives) {
      if (alt.relative_rank < options.support_min_relative_f) continue;
      if (!improves(below(alt.transform.inverse()), lift(alt.transform.inverse()))) continue;
      // Re-run from the alternative alone, scored as the others were.
      have_best = true;
      best_pose = alt.transform;
      best_pose_scale = best_scale;
      best_pose_f = 2.0;  // keep evaluate() from overwriting the seed
      seed_only = true;
      RegistrationResult f;
      const Score sc = evaluate(best_scale, false, &f);
      seed_only = false;
      if (sc.f < options.support_min_relative_f * s.f || sc.recall < options.min_fitness) continue;
      const double b = below(f.transform.inverse()), l = lift(f.transform.inverse());
      if (!improves(b, l)) continue;
      est.support_replaced = true;
      est.below_support_before = est.below_support;
      est.lift_before = est.lift;
      est.support_angle_deg = rotation_angle_between(f.transform.R, fit.transform.R) * 180.0 / M_PI;
      est.below_support = b;
      est.lift = l;
      return finish(f, sc);
    }
  }
  return finish(fit, s);
}

}  // namespace i2a::goal
