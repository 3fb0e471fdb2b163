#include "goal/goal_outputs.h"

#include <cmath>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/npy.h"
#include "goal/file_io.h"
#include "goal/json_writer.h"
#include "goal/matrix_text.h"
#include "goal/ply_io.h"
#include "goal/registration_report.h"

namespace i2a::goal {
namespace {

void matrix(JsonWriter& j, const Eigen::Matrix4d& m) {
  j.begin_array();
  for (int r = 0; r < 4; ++r) {
    const double row[4] = {m(r, 0), m(r, 1), m(r, 2), m(r, 3)};
    j.numbers(row, 4);
  }
  j.end_array();
}

void vec3(JsonWriter& j, const Eigen::Vector3d& v) {
  const double a[3] = {v.x(), v.y(), v.z()};
  j.numbers(a, 3);
}

void fit(JsonWriter& j, const RegistrationSummary& s) {
  j.begin_object();
  j.key("inlier_fraction").value(s.fitness);
  j.key("rmse_m").value(s.rmse);
  j.key("overlap").value(s.overlap);
  j.key("color_agreement").value(s.color_agreement);
  j.key("hypotheses").value(s.hypotheses);
  j.key("runner_up_relative_fitness").value(s.runner_up_fitness);
  j.key("runner_up_rotation_deg").value(s.runner_up_angle_deg);
  j.end_object();
}

}  // namespace

std::string goal_report_json(const GoalInputs& in, const GoalResult& r, const GoalProvenance& prov, const std::string& consistency_json) {
  JsonWriter j;
  j.begin_object();
  j.key("inputs").begin_object();
  j.key("rgb").value(prov.rgb);
  j.key("depth").value(prov.depth);
  j.key("depth_encoding").value(prov.depth_encoding);
  j.key("image_size").begin_array().value(in.depth.cols).value(in.depth.rows).end_array();
  j.key("intrinsics").numbers(prov.intrinsics.data(), prov.intrinsics.size());
  j.key("extrinsic").value(prov.extrinsic);
  j.key("anchor_mask").begin_object();
  j.key("path").value(prov.anchor_mask);
  j.key("file_size").begin_array().value(in.anchor_mask.source_width).value(in.anchor_mask.source_height).end_array();
  j.key("resampled").value(in.anchor_mask.resampled);
  j.key("pixels").value(r.anchor_pixels);
  j.end_object();
  j.key("action_mask").begin_object();
  j.key("given").value(r.action_mask_given);
  if (r.action_mask_given) {
    j.key("path").value(prov.action_mask);
    j.key("file_size").begin_array().value(in.action_mask->source_width).value(in.action_mask->source_height).end_array();
    j.key("resampled").value(in.action_mask->resampled);
  }
  j.end_object();
  j.key("object_cloud").begin_object().key("path").value(prov.object_cloud).key("points").value(in.object_cloud.size()).end_object();
  j.key("anchor_pose").begin_object().key("given").value(r.anchor_pose_given);
  if (r.anchor_pose_given) j.key("path").value(prov.anchor_pose).key("flipped_xy").value(prov.anchor_pose_flipped);
  j.end_object();
  j.key("scale2").value(in.scale2);
  j.key("policy_size").value(in.size);
  j.end_object();

  j.key("estimated").begin_array();
  if (!r.anchor_pose_given) j.value("anchor_pose");
  if (!r.action_mask_given) j.value("action_mask");
  j.end_array();

  j.key("scale").begin_object();
  j.key("rule").value("release bounding-box rule: min(anchor OBB extent / cloud AABB extent) * scale2");
  j.key("value").value(r.scale);
  j.key("release_rule_value").value(r.scale_rule);
  j.key("release_rule_value_uncleaned_anchor").value(r.scale_raw_anchor);
  j.key("searched").value(r.scale_searched);
  if (r.scale_searched) {
    j.key("search").value("release rule * 2^(k/4), k = -8..8, best F of anchor recall and silhouette precision");
    j.key("sweep").begin_array();
    for (const auto& sf : r.scale_sweep) j.begin_array().value(sf.first).value(sf.second).end_array();
    j.end_array();
  }
  j.key("anchor_obb_extent_m");
  vec3(j, r.anchor_obb_extent);
  j.key("cloud_aabb_extent");
  vec3(j, r.cloud_aabb_extent);
  j.key("anchor_points").value(r.anchor_points);
  j.key("anchor_points_cleaned").value(r.anchor_points_clean);
  j.end_object();

  j.key("anchor_pose").begin_object();
  j.key("source").value(r.anchor_pose_given ? "given" : "estimated: observed anchor registered to the scaled foreground");
  j.key("frame").value("camera <- centred, scaled reconstruction");
  j.key("matrix");
  matrix(j, r.anchor_pose.matrix());
  if (r.anchor_fit.ran) {
    j.key("fit");
    fit(j, r.anchor_fit);
    j.key("silhouette_precision").value(r.anchor_silhouette_precision);
    j.key("below_table_fraction").value(r.anchor_below_support);
    j.key("lift_above_observed_m").value(r.anchor_lift);
    if (r.anchor_support_choice) {
      j.key("replaced_best_pose_by_support_check").begin_object();
      j.key("below_table_before").value(r.anchor_support_choice->violation_before);
      j.key("below_table_after").value(r.anchor_support_choice->violation_after);
      j.key("lift_before_m").value(r.anchor_lift_before);
      j.key("lift_after_m").value(r.anchor_lift);
      j.key("rotation_between_deg").value(r.anchor_support_choice->angle_deg);
      j.end_object();
    }
    j.key("anchor_part_points").value(r.anchor_part_points);
  }
  j.end_object();

  j.key("action_object").begin_object();
  j.key("source").value(r.action_mask_given ? "given mask" : "geometric proposal: clusters above the table plane, anchor and robot removed");
  j.key("pixels").value(r.action_pixels);
  j.key("points").value(r.action_points);
  j.key("initial_centroid_world_m");
  vec3(j, r.initial_centroid);
  if (r.table) {
    j.key("table_plane").begin_object();
    j.key("normal");
    vec3(j, r.table->plane.normal);
    j.key("offset").value(r.table->plane.offset);
    j.key("inlier_fraction").value(r.table->inlier_fraction);
    j.end_object();
  }
  if (!r.action_mask_given) {
    j.key("chosen_candidate").value(r.chosen_candidate);
    j.key("candidates").begin_array();
    for (const CandidateSummary& c : r.candidates) {
      j.begin_object();
      j.key("pixels").value(c.pixels);
      j.key("colour_split").value(c.colour_split);
      j.key("height_m").value(c.height);
      j.key("centroid_world_m");
      vec3(j, c.centroid);
      j.key("registered").value(c.registered);
      if (c.registered) {
        j.key("rank").value(c.rank);
        j.key("fit");
        fit(j, c.fit);
      } else {
        j.key("error").value(c.error);
      }
      j.end_object();
    }
    j.end_array();
  }
  j.end_object();

  j.key("t_obj").begin_object();
  j.key("convention").value("world frame; R rotates about the initial centroid, t = displacement of that centroid (x' = R (x - c) + c + t)");
  j.key("matrix");
  matrix(j, r.t_obj.matrix());
  j.key("matrix_origin_convention");
  matrix(j, r.t_obj_origin.matrix());
  j.key("rotation_deg").value(rotation_angle(r.t_obj.R) * 180.0 / M_PI);
  j.key("translation_m").value(r.t_obj.t.norm());
  j.key("method").value("correspondence-free: centroid + principal-axes + SO(3)-grid hypotheses, trimmed ICP with Kabsch / point-to-plane steps");
  j.key("fit");
  fit(j, r.t_obj_fit);
  j.key("target").begin_object();
  j.key("what").value("posed foreground minus its anchor part: colour-separated anchor points and points carved by the anchor's silhouette");
  j.key("points").value(r.target_points);
  j.key("carved_by_silhouette").value(r.target_carved);
  j.key("removed_by_colour").value(r.target_colour_removed);
  j.end_object();
  j.key("free_space").begin_object();
  j.key("violation").value(r.t_obj_free_space_violation);
  j.key("what").value("share of the moved action object shown in front of the goal view by more than the margin");
  if (r.free_space_choice) {
    j.key("replaced_best_registration").begin_object();
    j.key("violation_before").value(r.free_space_choice->violation_before);
    j.key("violation_after").value(r.free_space_choice->violation_after);
    j.key("rotation_between_deg").value(r.free_space_choice->angle_deg);
    j.end_object();
  }
  j.end_object();
  j.key("verdict").value(verdict_name(r.t_obj_verdict));
  j.key("reasons").begin_array();
  for (const std::string& w : r.t_obj_reasons) j.value(w);
  j.end_array();
  j.key("notes").begin_array();
  for (const std::string& w : r.t_obj_notes) j.value(w);
  j.end_array();
  j.key("registration");
  write_registration_verdict(j, r.t_obj_registration);
  j.key("doubtful").value(r.t_obj_verdict == RegistrationVerdict::kDoubtful);
  j.key("warnings").begin_array();
  for (const std::string& w : r.t_obj_warnings) j.value(w);
  j.end_array();
  j.end_object();

  j.key("goal").begin_object();
  j.key("image_size").begin_array().value(r.goal_image.rgb.cols).value(r.goal_image.rgb.rows).end_array();
  j.key("depth_test").value(true);
  j.key("filled_pixels").value(r.goal_image.filled);
  j.key("filled_fraction").value(static_cast<double>(r.goal_image.filled) / std::max(1, r.goal_image.rgb.cols * r.goal_image.rgb.rows));
  j.key("cloud_points").value(r.goal_cloud.size());
  j.key("background_points").value(r.background_points);
  j.key("object_points").value(r.object_points);
  j.key("cloud_frame").value("world");
  j.end_object();

  j.key("timing_s").begin_object().key("assembly").value(r.seconds_assembly).key("total").value(r.seconds_total).end_object();
  if (!consistency_json.empty()) j.key("consistency").raw(consistency_json);
  j.end_object();
  return j.str() + "\n";
}

Status write_goal_outputs(const std::string& dir, const GoalResult& r, const std::string& report_json) {
  StagedOutputs staged(dir);
  // goal_rgb.png
  {
    cv::Mat bgr;
    cv::cvtColor(r.goal_image.rgb, bgr, cv::COLOR_RGB2BGR);
    std::vector<uint8_t> png;
    if (!cv::imencode(".png", bgr, png)) return Status::error("output goal_rgb.png: PNG encoding failed");
    I2A_RETURN_IF_ERROR(staged.stage("goal_rgb.png", std::string(png.begin(), png.end())));
  }
  // goal_xyz.npy
  {
    const cv::Mat& xyz = r.goal_image.xyz;
    const std::string tmp = staged.partial_path("goal_xyz.npy");
    std::vector<float> data(static_cast<size_t>(xyz.rows) * static_cast<size_t>(xyz.cols) * 3);
    for (int v = 0; v < xyz.rows; ++v) {
      const cv::Vec3f* row = xyz.ptr<cv::Vec3f>(v);
      for (int u = 0; u < xyz.cols; ++u) {
        for (int c = 0; c < 3; ++c) data[(static_cast<size_t>(v) * static_cast<size_t>(xyz.cols) + static_cast<size_t>(u)) * 3 + static_cast<size_t>(c)] = row[u][c];
      }
    }
    // Registered empty first so that a failed write is cleaned up too.
    I2A_RETURN_IF_ERROR(staged.stage("goal_xyz.npy", ""));
    I2A_RETURN_IF_ERROR(write_npy(tmp, NpyDtype::kF32, {xyz.rows, xyz.cols, 3}, data.data()));
  }
  // action_mask.png: the action object's pixels in the initial view, given or
  // estimated, so that an estimate can be checked by eye.
  if (!r.action_mask.empty()) {
    std::vector<uint8_t> png;
    if (!cv::imencode(".png", r.action_mask * 255, png)) return Status::error("output action_mask.png: PNG encoding failed");
    I2A_RETURN_IF_ERROR(staged.stage("action_mask.png", std::string(png.begin(), png.end())));
  }
  I2A_RETURN_IF_ERROR(staged.stage("goal_cloud.ply", serialize_ply(r.goal_cloud)));
  I2A_RETURN_IF_ERROR(staged.stage("t_obj.txt", format_matrix4(r.t_obj.matrix())));
  I2A_RETURN_IF_ERROR(staged.stage("report.json", report_json));
  return staged.commit();
}

}  // namespace i2a::goal
