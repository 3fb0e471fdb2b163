// Files written by `i2a goal`: goal_rgb.png (policy size, RGB), goal_xyz.npy
// (H, W, 3) float32 world xyz (0 where no point), goal_cloud.ply (P_G, world
// frame, binary), t_obj.txt (4x4, centroid convention), report.json, and
// action_mask.png (the action object's pixels in the initial view, given or
// estimated; 0/255).
//
// write_goal_outputs() stages all the files as "<name>.partial" in the
// output directory and renames them into place only when every one was
// written; on failure nothing of this run remains (file_io.h).
#pragma once

#include <string>
#include <vector>

#include "common/status.h"
#include "goal/goal_stage.h"

namespace i2a::goal {

// Where each input came from, for the report.
struct GoalProvenance {
  std::string rgb, depth, depth_encoding, extrinsic, anchor_mask, action_mask, object_cloud, anchor_pose;
  bool anchor_pose_flipped = false;
  std::vector<double> intrinsics;  // fx, fy, cx, cy as given
};

// report.json; `consistency_json` (may be empty) is embedded verbatim under
// "consistency".
std::string goal_report_json(const GoalInputs& in, const GoalResult& r, const GoalProvenance& prov, const std::string& consistency_json);

Status write_goal_outputs(const std::string& dir, const GoalResult& r, const std::string& report_json);

}  // namespace i2a::goal
