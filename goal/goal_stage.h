// The imagined-goal stage: from the initial RGB-D view, the anchor (and
// optionally action) mask, the reconstructed imagined foreground and the
// anchor's pose, build the goal point cloud P_G, the goal camera's RGB and
// world-xyz point image at the policy's resolution, and T_obj.
//
// Frames: scene points are back-projected in the camera frame (RLBench's
// negative focal lengths) and moved to the world frame with the
// camera-to-world extrinsic. The foreground cloud lives in the
// reconstruction's normalised frame; it is centred on its box centre,
// scaled by the release's bounding-box rule (reconstruction_scale.h) and
// moved into the camera frame by the anchor pose (camera <- model).
// P_G = background (scene minus anchor and action pixels) U posed
// foreground, world frame. T_obj is the rigid motion of the action object
// from the initial scene to the goal, world frame, in the convention the
// policy was trained on: R about the initial centroid, t = displacement of
// that centroid (rigid_transform.h).
//
// Missing inputs are estimated and reported as such: the anchor pose by
// registering the observed anchor points to the scaled foreground
// (anchor_pose_estimation.h; poses that sink the foreground into the table
// or float the anchor are replaced by a standing alternative), the action
// object by geometric proposals split by colour (object_proposals.h,
// colour_split.h), the candidate that best fits the imagined foreground
// being chosen. T_obj registers the action object to the posed foreground
// minus what the anchor's silhouette carves away, and among near-equal
// poses prefers one that keeps the object out of the goal view's free
// space. Doubts (weak fit, object in free space) are reported as
// warnings. Every failure is an error value naming the input; nothing is
// written by this module (see goal_outputs.h). docs/goal.md has the why.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "common/status.h"
#include "goal/camera.h"
#include "goal/goal_workspace.h"
#include "goal/mask_image.h"
#include "goal/point_cloud.h"
#include "goal/point_image_render.h"
#include "goal/registration.h"
#include "goal/rigid_transform.h"
#include "goal/support_plane.h"

namespace i2a::goal {

struct GoalInputs {
  cv::Mat rgb_bgr;                 // CV_8UC3 (cv::imread order)
  cv::Mat depth;                   // CV_64FC1 metres, same size
  double far_plane = 4.50;         // depth at/after which a pixel is "nothing hit" (<= 0: none)
  Intrinsics intrinsics;           // of rgb/depth
  RigidTransform camera_to_world;
  MaskImage anchor_mask;           // at the image's size
  std::optional<MaskImage> action_mask;
  PointCloud object_cloud;         // reconstruction frame
  std::optional<RigidTransform> anchor_pose;  // camera <- model, as used (already flipped if needed)
  double scale2 = 1.0;
  int size = 256;                  // policy image width = height
};

struct GoalOptions {
  int threads = 2;
  uint64_t seed = 1;               // support-plane RANSAC
  bool depth_test = true;          // false: the release's last-point-wins projection
  bool clean_anchor = true;        // erode the anchor mask 1 px, drop far pixels, keep the largest component
  double anchor_inlier = 0.01;     // metres, registration threshold for the anchor pose
  double object_inlier = 0.01;     // metres, registration threshold for T_obj
  double anchor_exclusion = 0.015; // T_obj target: posed points in the anchor's silhouette and not this far in front of its surface are the anchor's
  double silhouette_margin_px_at_1024 = 3.0;  // the anchor silhouette's dilation for that test (pose error), pixels at 1024
  bool target_colour_part = true;  // also leave the colour-separated anchor part out of the T_obj target
  size_t max_candidates = 4;       // action-object proposals tried
  int background_margin = 1;       // pixels: masks are dilated by this before removal from the background
  bool use_color = true;           // rank registration hypotheses by colour agreement too
  bool search_scale = true;        // estimated pose: search the scale around the release's rule
  size_t max_anchor_points = 8000; // observed anchor points used for the pose (strided)
  double color_tolerance = 80.0;   // RGB Euclidean distance (0..441)
  // Free-space check of T_obj: among registration poses ranked within
  // free_space_min_relative_rank of the best, take one whose moved object
  // shows in front of the goal view (by more than free_space_margin) at
  // least free_space_min_gain less often.
  bool support_check = true;       // estimated anchor pose: prefer poses that keep the foreground above the table (anchor_pose_estimation.h)
  bool free_space_check = true;
  double free_space_margin = 0.02;
  double free_space_min_relative_rank = 0.9;
  double free_space_min_gain = 0.1;
  // T_obj is reported doubtful (a warning, not an error) when its fit or
  // the free-space check is worse than these.
  double doubtful_fitness = 0.8;
  double doubtful_free_space = 0.15;
};

// When the free-space check replaced the registration's best pose.
struct FreeSpaceChoice {
  double violation_before = 0.0, violation_after = 0.0;
  double angle_deg = 0.0;          // between the two poses
};

struct RegistrationSummary {
  bool ran = false;
  double fitness = 0.0, rmse = 0.0, overlap = 0.0;
  double color_agreement = 1.0;
  double runner_up_fitness = 0.0, runner_up_angle_deg = 0.0;
  int hypotheses = 0;
  static RegistrationSummary from(const RegistrationResult& r);
};

struct CandidateSummary {
  bool colour_split = false;       // the colour-selected part of the previous proposal
  size_t pixels = 0;
  double height = 0.0;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  bool registered = false;
  double rank = 0.0;               // harmonic mean of fitness and overlap, times colour agreement
  std::string error;               // when registration failed
  RegistrationSummary fit;
};

struct GoalResult {
  // Outputs.
  PointImage goal_image;           // rgb (RGB order), xyz (world, float32), depth
  PointCloud goal_cloud;           // world frame
  RigidTransform t_obj;            // centroid convention, world
  RigidTransform t_obj_origin;     // the same motion, origin convention
  Eigen::Vector3d initial_centroid = Eigen::Vector3d::Zero();  // world, of the initial action points
  // Provenance and quality.
  bool anchor_pose_given = false, action_mask_given = false;
  RigidTransform anchor_pose;      // camera <- model
  RegistrationSummary anchor_fit, t_obj_fit;
  double scale = 0.0;              // used
  double scale_rule = 0.0;         // the release's rule on the cleaned anchor
  double scale_raw_anchor = 0.0;   // the release's rule on the uncleaned anchor
  bool scale_searched = false;
  std::vector<std::pair<double, double>> scale_sweep;  // (scale, F) tried
  double anchor_silhouette_precision = 0.0;
  size_t anchor_part_points = 0;   // foreground points taken as the anchor (colour), 0 = not estimated
  Eigen::Vector3d anchor_obb_extent = Eigen::Vector3d::Zero(), cloud_aabb_extent = Eigen::Vector3d::Zero();
  size_t anchor_pixels = 0, anchor_points = 0, anchor_points_clean = 0;
  size_t action_pixels = 0, action_points = 0;
  double anchor_below_support = 0.0;  // share of the posed foreground more than 1 cm below the table (estimated pose)
  double anchor_lift = 0.0;            // the posed anchor part's lowest points above the observed anchor's, metres
  std::optional<FreeSpaceChoice> anchor_support_choice;  // when the support check replaced the best-scoring anchor pose (below-table shares)
  double anchor_lift_before = 0.0;     // with anchor_support_choice: the replaced pose's lift
  double t_obj_free_space_violation = 0.0;  // share of the moved object in front of the goal view
  std::optional<FreeSpaceChoice> free_space_choice;
  std::vector<std::string> t_obj_warnings;  // the goal stage's own doubts (weak fit, free space); empty = none found
  // The verdict on T_obj (registration.h): the registration's, made
  // doubtful by any of the goal stage's warnings; its reasons are the
  // registration's followed by the warnings. report.json and the
  // consistency monitor use this one.
  RegistrationVerdict t_obj_verdict = RegistrationVerdict::kConfident;
  std::vector<std::string> t_obj_reasons;
  std::vector<std::string> t_obj_notes;            // evidence that settled an ambiguity (the goal view's free space)
  std::vector<RigidTransform> t_obj_alternatives;  // distinct poses the registration also found, centroid convention
  RegistrationResult t_obj_registration;           // the registration behind T_obj (figures, alternatives)
  size_t target_points = 0, target_carved = 0, target_colour_removed = 0;  // T_obj target: kept, carved by the silhouette, removed by colour
  size_t background_points = 0, object_points = 0;
  std::optional<PlaneFit> table;
  std::vector<CandidateSummary> candidates;
  int chosen_candidate = -1;
  cv::Mat action_mask;             // CV_8UC1 at the input size, given or estimated
  double seconds_assembly = 0.0, seconds_total = 0.0;
};

// `workspace` (optional): the large buffers, reused across calls
// (goal_workspace.h); the result does not depend on it.
Result<GoalResult> run_goal_stage(const GoalInputs& in, const GoalOptions& options, GoalWorkspace* workspace = nullptr);

// The assembly alone (scene -> P_G -> point images) for a given pose and
// action mask: what the benchmark times. `result` receives the outputs and
// counts; estimation fields are left untouched. A caller that reuses
// `result` and `workspace` across calls allocates no large buffer after
// the first.
Status assemble_goal(const GoalInputs& in, const RigidTransform& anchor_pose, const cv::Mat& action_mask, const GoalOptions& options,
                     GoalResult* result, GoalWorkspace* workspace = nullptr);

}  // namespace i2a::goal
