#include "goal/goal_stage.h"

#include <Eigen/LU>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>

#include <opencv2/imgproc.hpp>

#include "goal/anchor_pose_estimation.h"
#include "goal/colour_histogram.h"
#include "goal/colour_split.h"
#include "goal/object_proposals.h"
#include "goal/pixel_components.h"
#include "goal/reconstruction_scale.h"
#include "goal/scene_points.h"

namespace i2a::goal {

RegistrationSummary RegistrationSummary::from(const RegistrationResult& r) {
  RegistrationSummary s;
  s.ran = true;
  s.fitness = r.fitness;
  s.rmse = r.rmse;
  s.overlap = r.overlap;
  s.runner_up_fitness = r.runner_up_fitness;
  s.runner_up_angle_deg = r.runner_up_angle * 180.0 / M_PI;
  s.hypotheses = r.hypotheses;
  s.color_agreement = r.color_agreement;
  return s;
}

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// Everything both the full stage and the bare assembly need (in the workspace).
using Prepared = GoalPrepared;

// The nearest observed anchor depth within `radius` pixels of (u, v), 0 when
// there is none (the dilated rim of the silhouette).
double anchor_surface_depth(const ScenePoints& s, const cv::Mat& anchor_mask, int u, int v, int radius) {
  double best = 0.0;
  for (int y = std::max(0, v - radius); y <= std::min(s.height - 1, v + radius); ++y) {
    for (int x = std::max(0, u - radius); x <= std::min(s.width - 1, u + radius); ++x) {
      const size_t i = static_cast<size_t>(y) * static_cast<size_t>(s.width) + static_cast<size_t>(x);
      if (!anchor_mask.data[i] || !s.valid[i] || s.far[i]) continue;
      const double z = s.cam[i].z();
      if (best == 0.0 || z < best) best = z;
    }
  }
  return best;
}

// A fragment fits anywhere (fitness 1) but covers little of the imagined
// object: candidates are ranked by the harmonic mean of fitness and
// overlap, weighted by colour agreement.
double registration_rank(const RegistrationResult& r) {
  const double f = r.fitness, ov = r.overlap;
  return (f + ov > 0.0 ? 2.0 * f * ov / (f + ov) : 0.0) * r.color_agreement;
}

// Share of the moved object's points that project onto a filled pixel of
// the goal view and lie more than `margin` in front of it (they would be
// seen there, and are not).
double free_space_violation(const std::vector<Eigen::Vector3d>& object_world, const RigidTransform& motion, const PointImage& goal,
                            const GoalInputs& in, double margin) {
  const int size = goal.depth.cols;
  const Intrinsics k = in.intrinsics.scaled(static_cast<double>(size) / in.depth.cols);
  const RigidTransform w2c = in.camera_to_world.inverse();
  size_t seen = 0, in_front = 0;
  for (const Eigen::Vector3d& w : object_world) {
    const Eigen::Vector3d q = w2c.apply(motion.apply(w));
    const std::optional<Eigen::Vector2i> px = k.project(q, size, goal.depth.rows);
    if (!px) continue;
    const float d = goal.depth.at<float>(px->y(), px->x());
    if (!(d > 0.0f)) continue;
    ++seen;
    in_front += q.z() < static_cast<double>(d) - margin ? 1 : 0;
  }
  return seen ? static_cast<double>(in_front) / static_cast<double>(seen) : 0.0;
}

PointCloud scaled_model(const PointCloud& centred, double scale) {
  PointCloud m;
  m.colors = centred.colors;
  m.points.resize(centred.size());
  for (size_t i = 0; i < centred.size(); ++i) m.points[i] = centred.points[i] * scale;
  return m;
}

Status validate(const GoalInputs& in) {
  if (in.rgb_bgr.empty() || in.depth.empty()) return Status::error("goal: empty RGB or depth image");
  if (in.rgb_bgr.size() != in.depth.size()) {
    return Status::error("goal: RGB is " + std::to_string(in.rgb_bgr.cols) + "x" + std::to_string(in.rgb_bgr.rows) + " but depth is " +
                         std::to_string(in.depth.cols) + "x" + std::to_string(in.depth.rows));
  }
  if (in.size < 8 || in.size > 4096) return Status::error("goal: policy image size " + std::to_string(in.size) + " outside [8, 4096]");
  if (!(in.scale2 > 0.0) || !std::isfinite(in.scale2)) return Status::error("goal: scale2 must be a positive finite number");
  const auto check_mask = [&](const MaskImage& m, const char* what) -> Status {
    if (m.mask.empty() || m.mask.cols != in.depth.cols || m.mask.rows != in.depth.rows || m.mask.type() != CV_8UC1) {
      return Status::error(std::string("goal: ") + what + " is not a CV_8UC1 mask of the image's size");
    }
    return Status::ok();
  };
  I2A_RETURN_IF_ERROR(check_mask(in.anchor_mask, "anchor mask"));
  if (in.action_mask) I2A_RETURN_IF_ERROR(check_mask(*in.action_mask, "action mask"));
  I2A_RETURN_IF_ERROR(check_registrable(in.object_cloud.points, "object cloud"));
  if (!in.object_cloud.has_colors()) return Status::error("goal: object cloud has no colours (red, green, blue); the goal image needs them");
  if (in.anchor_pose) {
    const Eigen::Matrix3d r = in.anchor_pose->R;
    if (!in.anchor_pose->t.allFinite() || !r.allFinite() || (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-4 ||
        std::abs(r.determinant() - 1.0) > 1e-4) {
      return Status::error("goal: anchor pose is not a rigid transform");
    }
  }
  return Status::ok();
}

// Fills ws->prepared, reusing its buffers.
Status prepare(const GoalInputs& in, const GoalOptions& options, GoalResult* out, GoalWorkspace* ws) {
  I2A_RETURN_IF_ERROR(validate(in));
  Prepared& p = ws->prepared;
  const size_t pixels = in.depth.total();
  reserve_advised(&p.scene.cam, pixels, ws);
  reserve_advised(&p.scene.world, pixels, ws);
  reserve_advised(&p.scene.rgb, pixels, ws);
  I2A_RETURN_IF_ERROR(fill_scene_points(in.rgb_bgr, in.depth, in.intrinsics, in.camera_to_world, in.far_plane, &p.scene));
  p.anchor_pixels.clear();
  p.anchor_clean_pixels.clear();
  const ScenePoints& s = p.scene;
  for (size_t i = 0; i < s.valid.size(); ++i) {
    if (in.anchor_mask.mask.data[i] && s.valid[i]) p.anchor_pixels.push_back(i);
  }
  out->anchor_pixels = in.anchor_mask.count;
  out->anchor_points = p.anchor_pixels.size();
  if (p.anchor_pixels.size() < 10) {
    return Status::error("goal: the anchor mask covers " + std::to_string(p.anchor_pixels.size()) + " pixels with depth, need at least 10");
  }
  // Cleaning: mask-boundary pixels mix the object with what is behind it
  // (on thin parts, the floor 0.75 m below), which inflates the box the
  // release's scale rule measures.
  if (options.clean_anchor) {
    cv::Mat eroded;
    cv::erode(in.anchor_mask.mask, eroded, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3)));
    std::vector<uint8_t> sel(s.valid.size(), 0);
    for (size_t i = 0; i < sel.size(); ++i) sel[i] = eroded.data[i] && s.valid[i] && !s.far[i];
    std::vector<std::vector<size_t>> comps = pixel_components(s, sel, 0.01);
    size_t best = 0;
    for (size_t k = 1; k < comps.size(); ++k) {
      if (comps[k].size() > comps[best].size()) best = k;
    }
    if (!comps.empty() && comps[best].size() >= 10) p.anchor_clean_pixels = comps[best];
  }
  if (p.anchor_clean_pixels.empty()) p.anchor_clean_pixels = p.anchor_pixels;
  out->anchor_points_clean = p.anchor_clean_pixels.size();

  std::vector<Eigen::Vector3d> raw, clean;
  for (size_t i : p.anchor_pixels) raw.push_back(s.cam[i]);
  for (size_t i : p.anchor_clean_pixels) clean.push_back(s.cam[i]);
  out->scale_raw_anchor = release_scale(raw, in.object_cloud.points, in.scale2);
  out->scale = release_scale(clean, in.object_cloud.points, in.scale2);
  out->anchor_obb_extent = oriented_box_extent(clean);
  const Aabb box = compute_aabb(in.object_cloud.points);
  out->cloud_aabb_extent = box.extent();
  if (!(out->scale > 0.0) || !std::isfinite(out->scale)) return Status::error("goal: the bounding-box scale rule gave a non-positive scale");
  p.centred.colors = in.object_cloud.colors;
  p.centred.points.resize(in.object_cloud.size());
  const Eigen::Vector3d c = box.center();
  for (size_t i = 0; i < in.object_cloud.size(); ++i) p.centred.points[i] = in.object_cloud.points[i] - c;
  out->scale_rule = out->scale;
  return Status::ok();
}

// P_G goes straight into out->goal_cloud, the camera-frame points into the
// workspace: a caller reusing both allocates nothing large.
Status assemble(const Prepared& p, const PointCloud& model, const GoalInputs& in, const RigidTransform& pose, const cv::Mat& action_mask,
                const GoalOptions& options, GoalResult* out, GoalWorkspace* ws) {
  const ScenePoints& s = p.scene;
  cv::Mat removed;
  cv::bitwise_or(in.anchor_mask.mask, action_mask.empty() ? cv::Mat::zeros(in.anchor_mask.mask.size(), CV_8UC1) : action_mask, removed);
  if (options.background_margin > 0) {
    const int m = options.background_margin;
    cv::dilate(removed, removed, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * m + 1, 2 * m + 1)));
  }
  // Camera-frame points (for projection), world points (stored), colours.
  std::vector<Eigen::Vector3d>& cam = ws->assembly_cam;
  std::vector<Eigen::Vector3d>& world = out->goal_cloud.points;
  std::vector<Rgb8>& colors = out->goal_cloud.colors;
  cam.clear();
  world.clear();
  colors.clear();
  const size_t n_max = s.valid.size() + model.size();
  reserve_advised(&cam, n_max, ws);
  reserve_advised(&world, n_max, ws);
  reserve_advised(&colors, n_max, ws);
  for (size_t i = 0; i < s.valid.size(); ++i) {
    if (!s.valid[i] || removed.data[i]) continue;
    cam.push_back(s.cam[i]);
    world.push_back(s.world[i]);
    colors.push_back(s.rgb[i]);
  }
  out->background_points = cam.size();
  for (size_t i = 0; i < model.size(); ++i) {
    const Eigen::Vector3d q = pose.apply(model.points[i]);
    cam.push_back(q);
    world.push_back(in.camera_to_world.apply(q));
    colors.push_back(model.colors[i]);
  }
  out->object_points = model.size();
  // The policy camera: the same camera at the policy's resolution.
  Intrinsics k = in.intrinsics;
  const double sx = static_cast<double>(in.size) / s.width, sy = static_cast<double>(in.size) / s.height;
  k.fx *= sx;
  k.cx *= sx;
  k.fy *= sy;
  k.cy *= sy;
  out->goal_image = render_point_image(cam, world, colors, k, in.size, in.size, options.depth_test);
  return Status::ok();
}

}  // namespace

Status assemble_goal(const GoalInputs& in, const RigidTransform& anchor_pose, const cv::Mat& action_mask, const GoalOptions& options,
                     GoalResult* result, GoalWorkspace* workspace) {
  GoalWorkspace local;
  GoalWorkspace* ws = workspace != nullptr ? workspace : &local;
  I2A_RETURN_IF_ERROR(prepare(in, options, result, ws));
  return assemble(ws->prepared, scaled_model(ws->prepared.centred, result->scale), in, anchor_pose, action_mask, options, result, ws);
}

Result<GoalResult> run_goal_stage(const GoalInputs& in, const GoalOptions& options, GoalWorkspace* workspace) {
  const auto t0 = Clock::now();
  GoalResult out;
  GoalWorkspace local;
  GoalWorkspace* ws = workspace != nullptr ? workspace : &local;
  I2A_RETURN_IF_ERROR(prepare(in, options, &out, ws));
  const Prepared& p = ws->prepared;
  const ScenePoints& s = p.scene;

  // The table: where the proposals stand, and what the posed foreground
  // must not sink into. Fitted whether or not the action mask is given; a
  // scene without one is an error only where a proposal needs it.
  PlaneFitOptions po;
  po.seed = options.seed;
  std::vector<uint8_t> exclude(s.valid.size(), 0);
  for (size_t i : p.anchor_pixels) exclude[i] = 1;
  const Result<PlaneFit> plane = fit_support_plane(s, &exclude, po);
  if (plane.is_ok()) out.table = plane.value();

  // Anchor pose (and scale): given, or estimated (anchor_pose_estimation.h).
  out.anchor_pose_given = in.anchor_pose.has_value();
  std::vector<uint8_t> anchor_part(p.centred.size(), 0);
  bool color_part = false;
  if (in.anchor_pose) {
    out.anchor_pose = *in.anchor_pose;
    // The anchor part by colour, for the T_obj target (as when estimating).
    std::vector<Rgb8> obs_rgb;
    for (size_t i : p.anchor_clean_pixels) obs_rgb.push_back(s.rgb[i]);
    anchor_part = anchor_colored(obs_rgb, p.centred.colors, 0.002);
    size_t n = 0;
    for (uint8_t a : anchor_part) n += a;
    color_part = options.use_color && static_cast<double>(n) >= 0.15 * static_cast<double>(p.centred.size()) && n + 10 < p.centred.size();
  } else {
    std::vector<Eigen::Vector3d> obs;
    std::vector<Rgb8> obs_rgb;
    for (size_t k : stride_subsample(p.anchor_clean_pixels.size(), options.max_anchor_points)) {
      const size_t i = p.anchor_clean_pixels[k];
      obs.push_back(s.cam[i]);
      obs_rgb.push_back(s.rgb[i]);
    }
    AnchorPoseOptions ao;
    ao.inlier_distance = options.anchor_inlier;
    ao.color_tolerance = options.color_tolerance;
    ao.threads = options.threads;
    ao.search_scale = options.search_scale;
    if (plane.is_ok() && options.support_check) {
      // The plane in the camera frame: n_w . (R x + t) + d = 0.
      const Plane& w = plane.value().plane;
      Plane c;
      c.normal = in.camera_to_world.R.transpose() * w.normal;
      c.offset = w.normal.dot(in.camera_to_world.t) + w.offset;
      ao.support_camera = c;
    }
    Result<AnchorPoseEstimate> est = estimate_anchor_pose(obs, obs_rgb, p.centred, out.scale, in.anchor_mask.mask, in.intrinsics, ao);
    if (!est.is_ok()) return Status::error("goal: anchor pose estimation failed: " + est.status().message());
    out.anchor_pose = est.value().pose;
    out.anchor_fit = RegistrationSummary::from(est.value().fit);
    out.scale = est.value().scale;
    out.scale_searched = options.search_scale;
    out.scale_sweep = est.value().sweep;
    out.anchor_silhouette_precision = est.value().precision;
    out.anchor_part_points = est.value().anchor_part_points;
    out.anchor_below_support = est.value().below_support;
    out.anchor_lift = est.value().lift;
    out.anchor_lift_before = est.value().lift_before;
    if (est.value().support_replaced) {
      out.anchor_support_choice = FreeSpaceChoice{est.value().below_support_before, est.value().below_support, est.value().support_angle_deg};
    }
    color_part = est.value().used_color_part;
    anchor_part = est.value().anchor_part;
  }
  const PointCloud model = scaled_model(p.centred, out.scale);

  // T_obj target: the posed foreground in the world frame minus its anchor
  // part, so that the action object cannot be matched onto the anchor. The
  // anchor has not moved, so the initial view shows where it is: a posed
  // point that projects inside the anchor's silhouette (dilated for pose
  // error) and lies on or behind the observed anchor surface is the
  // anchor's (its hidden back included) or hidden by it; so is, when the
  // colours separate them, a point of the colour-separated anchor part.
  // What the carving keeps lies in front of the anchor or outside its
  // silhouette: the action object (a knife standing out of its block).
  cv::Mat silhouette;
  {
    const int m = std::max(1, static_cast<int>(std::lround(options.silhouette_margin_px_at_1024 * s.width / 1024.0)));
    cv::dilate(in.anchor_mask.mask, silhouette, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * m + 1, 2 * m + 1)));
  }
  // The observed anchor surface depth under the dilated silhouette: the
  // nearest anchor depth in a small window (the dilated rim has none).
  // Only colours the observed anchor shows at all are carved: an action
  // object placed inside the anchor (a cup in a cup) is hidden by it but
  // is not the anchor, and T_obj needs it.
  std::vector<Rgb8> anchor_rgb;
  for (size_t i : p.anchor_clean_pixels) anchor_rgb.push_back(s.rgb[i]);
  const SmoothedHistogram anchor_colours(anchor_rgb);
  constexpr double kMinAnchorShare = 0.002;
  std::vector<Eigen::Vector3d> target;
  std::vector<Rgb8> target_rgb;
  size_t carved = 0, colour_removed = 0;
  for (size_t i = 0; i < model.size(); ++i) {
    const Eigen::Vector3d q = out.anchor_pose.apply(model.points[i]);
    if (options.target_colour_part && color_part && anchor_part[i]) {
      ++colour_removed;
      continue;
    }
    const std::optional<Eigen::Vector2i> px = in.intrinsics.project(q, s.width, s.height);
    if (px && silhouette.at<uint8_t>(px->y(), px->x()) && anchor_colours.share(model.colors[i]) >= kMinAnchorShare) {
      const double surface = anchor_surface_depth(s, in.anchor_mask.mask, px->x(), px->y(), 3);
      if (!(surface > 0.0) || q.z() >= surface - options.anchor_exclusion) {
        ++carved;
        continue;
      }
    }
    target.push_back(in.camera_to_world.apply(q));
    target_rgb.push_back(model.colors[i]);
  }
  out.target_points = target.size();
  out.target_carved = carved;
  out.target_colour_removed = colour_removed;
  if (target.size() < 10) return Status::error("goal: the posed foreground has no points away from the anchor; it cannot hold the action object");

  // Once per episode, before execution: more thorough than the defaults.
  RegistrationOptions ro = RegistrationOptions::thorough();
  ro.symmetric = false;  // tuned on the seven tasks; the symmetric search breaks five of them (docs/goal.md)
  ro.inlier_distance = options.object_inlier;
  ro.threads = options.threads;
  const auto world_points = [&s](const std::vector<size_t>& pixels) {
    std::vector<Eigen::Vector3d> pts;
    pts.reserve(pixels.size());
    for (size_t i : pixels) pts.push_back(s.world[i]);
    return pts;
  };
  const auto pixel_colors = [&s](const std::vector<size_t>& pixels) {
    std::vector<Rgb8> c;
    c.reserve(pixels.size());
    for (size_t i : pixels) c.push_back(s.rgb[i]);
    return c;
  };
  std::vector<Rgb8> source_rgb;
  const auto with_colors = [&](const std::vector<size_t>& pixels) {
    RegistrationOptions o = ro;
    if (options.use_color) {
      source_rgb = pixel_colors(pixels);
      o.source_colors = &source_rgb;
      o.target_colors = &target_rgb;
      o.color_tolerance = options.color_tolerance;
    }
    return o;
  };
  std::vector<Eigen::Vector3d> action_points;
  std::vector<size_t> registered_pixels;  // the source of t_fit
  RegistrationResult t_fit;
  out.action_mask_given = in.action_mask.has_value();
  if (in.action_mask) {
    std::vector<size_t> pixels;
    for (size_t i = 0; i < s.valid.size(); ++i) {
      if (in.action_mask->mask.data[i] && s.valid[i]) pixels.push_back(i);
    }
    out.action_pixels = in.action_mask->count;
    if (pixels.size() < 10) return Status::error("goal: the action mask covers " + std::to_string(pixels.size()) + " pixels with depth, need at least 10");
    action_points = world_points(pixels);
    Result<RegistrationResult> r = register_clouds(action_points, target, with_colors(pixels));
    if (!r.is_ok()) return Status::error("goal: T_obj registration failed: " + r.status().message());
    t_fit = r.value();
    registered_pixels = pixels;
    out.action_mask = in.action_mask->mask.clone();
  } else {
    if (!plane.is_ok()) return Status::error("goal: no action mask given and " + plane.status().message());
    const ProposalResult props = propose_objects(s, plane.value().plane, in.anchor_mask.mask, ProposalOptions{});
    if (props.candidates.empty()) {
      return Status::error("goal: no action mask given and no object found on the table besides the anchor and the robot; pass --action-mask");
    }
    // Each proposal is tried as it is and, when it holds more than one
    // object (a knife on its board, a roll on its holder), as its part whose
    // colours the imagined action object shows at least as often as the
    // proposal does (anchor_colored() with the roles swapped).
    std::vector<ObjectProposal> tries;
    ColourSplitOptions split;
    split.min_pixels = static_cast<size_t>(std::max(10.0, ProposalOptions{}.min_pixels_at_256 * static_cast<double>(s.width) * s.height / (256.0 * 256.0)));
    for (size_t c = 0; c < props.candidates.size() && c < options.max_candidates; ++c) {
      tries.push_back(props.candidates[c]);
      std::optional<ObjectProposal> part = split_by_colour(s, props.candidates[c], target_rgb, plane.value().plane, split);
      if (part) tries.push_back(std::move(*part));
    }
    double best_fit = -1.0;
    for (size_t c = 0; c < tries.size(); ++c) {
      const ObjectProposal& prop = tries[c];
      CandidateSummary cs;
      cs.colour_split = prop.colour_split;
      cs.pixels = prop.pixels.size();
      cs.height = prop.height;
      cs.centroid = prop.centroid;
      const std::vector<Eigen::Vector3d> pts = world_points(prop.pixels);
      Result<RegistrationResult> r = register_clouds(pts, target, with_colors(prop.pixels));
      if (r.is_ok()) {
        cs.registered = true;
        cs.fit = RegistrationSummary::from(r.value());
        const double rank = registration_rank(r.value());
        cs.rank = rank;
        if (rank > best_fit) {
          best_fit = rank;
          out.chosen_candidate = static_cast<int>(c);
          t_fit = r.value();
          registered_pixels = prop.pixels;
          // The whole object (a part grown by colour) sets the mask and the
          // centroid; the part is what was registered.
          const std::vector<size_t>& object = prop.object_pixels.empty() ? prop.pixels : prop.object_pixels;
          action_points = world_points(object);
          out.action_pixels = object.size();
          ObjectProposal whole;
          whole.pixels = object;
          out.action_mask = proposal_mask(s, whole);
        }
      } else {
        cs.error = r.status().message();
      }
      out.candidates.push_back(cs);
    }
    if (out.chosen_candidate < 0) {
      return Status::error("goal: no action-object candidate fits the imagined foreground (" + std::to_string(out.candidates.size()) +
                           " tried: " + out.candidates.front().error + "); pass --action-mask");
    }
  }
  // The goal view (it does not depend on T_obj) says where there is free
  // space: the whole initial object moved by T_obj should not show in front
  // of what the goal view shows. Registration alone cannot tell a knife's
  // handle from its twin turned end over end, when the imagined goal hides
  // the blade in the block; the blade sticking out into free space can.
  const auto ta = Clock::now();
  I2A_RETURN_IF_ERROR(assemble(p, model, in, out.anchor_pose, out.action_mask, options, &out, ws));
  out.seconds_assembly = seconds_since(ta);
  const auto violation = [&](const RigidTransform& motion) {
    return free_space_violation(action_points, motion, out.goal_image, in, options.free_space_margin);
  };
  out.t_obj_free_space_violation = violation(t_fit.transform);
  if (options.free_space_check) {
    const double rank0 = registration_rank(t_fit);
    for (const RegistrationResult::Alternative& alt : t_fit.alternatives) {
      if (alt.relative_rank < options.free_space_min_relative_rank) continue;
      if (violation(alt.transform) > out.t_obj_free_space_violation - options.free_space_min_gain) continue;
      // Polish the alternative as the winner was, from it alone.
      RegistrationOptions o = with_colors(registered_pixels);
      o.guesses_only();
      o.initial_guesses = {alt.transform};
      Result<RegistrationResult> r = register_clouds(world_points(registered_pixels), target, o);
      if (!r.is_ok() || registration_rank(r.value()) < options.free_space_min_relative_rank * rank0) continue;
      const double v = violation(r.value().transform);
      if (v > out.t_obj_free_space_violation - options.free_space_min_gain) continue;
      FreeSpaceChoice choice;
      choice.violation_before = out.t_obj_free_space_violation;
      choice.violation_after = v;
      choice.angle_deg = rotation_angle_between(r.value().transform.R, t_fit.transform.R) * 180.0 / M_PI;
      out.free_space_choice = choice;
      out.t_obj_free_space_violation = v;
      t_fit = r.value();
      break;
    }
  }
  out.action_points = action_points.size();
  out.t_obj_fit = RegistrationSummary::from(t_fit);
  out.t_obj_origin = t_fit.transform;
  out.initial_centroid = compute_centroid(action_points);
  out.t_obj = to_centroid_convention(t_fit.transform, out.initial_centroid);
  // Evidence a user should see before trusting T_obj (stack_cups: the
  // imagined cup is mostly hidden inside the other, 70 % of the real one
  // fits it).
  char buf[200];
  if (out.t_obj_fit.fitness < options.doubtful_fitness) {
    std::snprintf(buf, sizeof buf, "only %.0f %% of the action object's points fit the imagined one (below %.0f %%)", 100.0 * out.t_obj_fit.fitness,
                  100.0 * options.doubtful_fitness);
    out.t_obj_warnings.emplace_back(buf);
  }
  if (out.t_obj_free_space_violation > options.doubtful_free_space) {
    std::snprintf(buf, sizeof buf, "%.0f %% of the moved action object shows in front of the goal view (above %.0f %%)",
                  100.0 * out.t_obj_free_space_violation, 100.0 * options.doubtful_free_space);
    out.t_obj_warnings.emplace_back(buf);
  }
  // An ambiguity the goal view settles is no longer one: when every
  // alternative the registration ranks comparably shows the moved object
  // in front of the goal view clearly more often than T_obj does, the goal
  // view has chosen, and the verdict is the registration's without it.
  RegistrationOptions judged = ro;
  if (t_fit.verdict == RegistrationVerdict::kAmbiguous && options.free_space_check) {
    bool settled = true;
    double worst_gap = 1.0;
    for (const RegistrationResult::Alternative& alt : t_fit.alternatives) {
      if (alt.relative_rank < ro.ambiguous_rank) continue;
      const double gap = violation(alt.transform) - out.t_obj_free_space_violation;
      worst_gap = std::min(worst_gap, gap);
      if (gap < options.free_space_min_gain) settled = false;
    }
    if (settled) {
      judged.ambiguous_rank = 2.0;  // no alternative counts: the goal view ruled them out
      judge(judged, &t_fit);
      std::snprintf(buf, sizeof buf,
                    "the registration's comparable alternatives were ruled out by the goal view: each shows at least %.0f %% more of the moved object "
                    "in front of it",
                    100.0 * worst_gap);
      out.t_obj_notes.emplace_back(buf);
    }
  }
  out.t_obj_registration = t_fit;
  out.t_obj_verdict = t_fit.verdict;
  out.t_obj_reasons = t_fit.reasons;
  for (const std::string& w : out.t_obj_warnings) out.t_obj_reasons.push_back("doubtful: " + w);
  if (!out.t_obj_warnings.empty() && out.t_obj_verdict == RegistrationVerdict::kConfident) out.t_obj_verdict = RegistrationVerdict::kDoubtful;
  for (const RegistrationResult::Alternative& a : t_fit.alternatives) {
    out.t_obj_alternatives.push_back(to_centroid_convention(a.transform, out.initial_centroid));
  }
  out.seconds_assembly = seconds_since(ta);
  out.seconds_total = seconds_since(t0);
  return out;
}

}  // namespace i2a::goal
