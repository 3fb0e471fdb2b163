// Geometric proposals for the action object when no mask is given.
//
// Points higher than min_height above the support plane (and below
// max_height) are grouped into connected components on the pixel grid
// (4-neighbours joined when their 3D distance is below join_distance);
// components that come within merge_distance of each other in 3D are merged
// (self-occlusion splits a cup into rim and body).
// Pixels of the anchor mask (dilated by anchor_margin pixels) never join a
// component, so an object touching the anchor is still separated from it.
// Components are then dropped as: too small (min_pixels, scaled to a 256 x 256
// image), or the robot: touching the image's top row or taller than
// robot_height above the table (RLBench's arm rises out of view), and any
// component within robot_margin of those (occlusion splits the arm into
// pieces). What remains are the candidates, largest first. World frame,
// metres.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "common/status.h"
#include "goal/point_cloud.h"
#include "goal/scene_points.h"
#include "goal/support_plane.h"

namespace i2a::goal {

struct ProposalOptions {
  double min_height = 0.005;
  double max_height = 3.0;
  double join_distance = 0.01;
  double merge_distance = 0.015;
  int anchor_margin = 2;
  int min_pixels_at_256 = 25;
  double robot_height = 0.40;
  double robot_margin = 0.03;
};

struct ObjectProposal {
  std::vector<size_t> pixels;   // pixel indices (v * width + u)
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();  // world
  double height = 0.0;          // max height above the table, metres
  bool touches_top = false;
  bool colour_split = false;    // a colour-selected part of a proposal (colour_split.h)
  std::vector<size_t> object_pixels;  // the whole object when it is more than `pixels` (the registered part); empty = the same
};

struct ProposalResult {
  std::vector<ObjectProposal> candidates;
  int rejected_small = 0, rejected_robot = 0;
};

ProposalResult propose_objects(const ScenePoints& scene, const Plane& table, const cv::Mat& anchor_mask, const ProposalOptions& options);

// Pixel mask (CV_8UC1, 1 = in proposal) of a proposal.
cv::Mat proposal_mask(const ScenePoints& scene, const ObjectProposal& p);

}  // namespace i2a::goal
