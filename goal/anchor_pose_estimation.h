// Estimation of the anchor's pose (and of the reconstruction's metric scale)
// when no pose estimator output is given.
//
// The reconstructed foreground holds the anchor and the action object in
// their imagined arrangement; the initial view shows the anchor without it.
// So only the foreground's anchor part is registered to the observed anchor:
// the points whose colour the observed anchor shows at least as often as the
// foreground does (16^3-bin RGB histograms smoothed over neighbouring
// bins, a bin needing min_bin_fraction of the anchor's pixels). When that
// part is too small to stand for the anchor (colours not distinctive: the
// white roll on the white stand), the whole foreground is used.
//
// Scale: the release's bounding-box rule gives s0. Its paired box axes make
// it unreliable (a factor 4 off on some of the shared tasks), so the scale
// is searched over s0 * 2^(k/4), k = -8..8, coarse to fine: at each scale
// the observed anchor is registered to the scaled anchor part and scored by
// F = 2PR / (P + R), R = fraction of observed anchor points within 0.75 of
// inlier_distance of the model (a slightly wrong scale still fits within the
// full threshold), P = fraction of the posed anchor part's
// visible pixels (z-buffered at a quarter of the image resolution) that lie
// on the anchor mask. A model too small cannot cover the anchor (R drops),
// one too large spills out of its silhouette (P drops). The scale with the
// best F is refined with the full registration settings.
#pragma once

#include <optional>

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "common/status.h"
#include "goal/camera.h"
#include "goal/point_cloud.h"
#include "goal/registration.h"
#include "goal/support_plane.h"
#include "goal/rigid_transform.h"

namespace i2a::goal {

struct AnchorPoseOptions {
  double inlier_distance = 0.01;
  double color_tolerance = 80.0;
  double min_bin_fraction = 0.002;
  double min_part_fraction = 0.15;  // of the foreground, else use all of it
  double min_fitness = 0.3;         // of the observed anchor, at the chosen scale
  double recall_fraction = 0.75;    // recall is counted within this fraction of inlier_distance
  bool search_scale = true;
  // The support (table) plane in the camera frame, when known. The imagined
  // arrangement stands where the observed anchor stands: when the best pose
  // sinks more than support_min_gain of the whole posed foreground (anchor
  // and action object) more than support_margin below the table, or lifts
  // the anchor part's lowest points more than support_max_lift above the
  // observed anchor's, a near-equal alternative pose (a cup end over end)
  // that does neither is taken instead.
  std::optional<Plane> support_camera;
  double support_margin = 0.01;
  double support_min_gain = 0.1;
  double support_max_lift = 0.02;
  double support_min_relative_f = 0.9;
  int threads = 2;
};

struct AnchorPoseEstimate {
  RigidTransform pose;            // camera <- centred model scaled by `scale`
  double scale = 0.0;             // used
  double release_scale = 0.0;     // the bounding-box rule's value
  double f_score = 0.0, precision = 0.0, recall = 0.0;
  RegistrationResult fit;
  std::vector<uint8_t> anchor_part;  // per foreground point: 1 = anchor colour
  size_t anchor_part_points = 0;
  bool used_color_part = false;
  std::vector<std::pair<double, double>> sweep;  // (scale, F) tried
  double below_support = 0.0;     // share of the posed foreground below the support plane (0 without one)
  double lift = 0.0;              // the posed anchor part's lowest points above the observed anchor's, metres
  bool support_replaced = false;  // the support check replaced the best-scoring pose
  double below_support_before = 0.0, lift_before = 0.0, support_angle_deg = 0.0;
};

// observed: anchor points (camera frame) and their colours; centred_cloud:
// the foreground centred on its box centre, unscaled, with colours;
// anchor_mask: CV_8UC1 at the image size; k: the image's intrinsics.
Result<AnchorPoseEstimate> estimate_anchor_pose(const std::vector<Eigen::Vector3d>& observed, const std::vector<Rgb8>& observed_rgb,
                                                const PointCloud& centred_cloud, double release_scale, const cv::Mat& anchor_mask,
                                                const Intrinsics& k, const AnchorPoseOptions& options);

// The colour test above, exposed for T_obj (foreground minus anchor part).
std::vector<uint8_t> anchor_colored(const std::vector<Rgb8>& observed_rgb, const std::vector<Rgb8>& cloud_rgb, double min_bin_fraction);

}  // namespace i2a::goal
