// The goal stage end to end.
//
// Synthetic: a ray-cast table top with an anchor box and an action box, and
// an "imagined" foreground that puts the action box on the anchor by a known
// motion, given in a rotated, scaled reconstruction frame. With the pose and
// the action mask given, T_obj must come back within 1 degree / 2 mm and the
// goal point image must match the analytic goal view; without them, the
// stage must estimate both. Errors: bad masks, non-rigid poses, degenerate
// clouds, all named; the CLI writes all files or none.
//
// Real: the seven shared RLBench tasks from the shared data alone
// (anchor pose and action mask estimated).
#include <gtest/gtest.h>

#include <algorithm>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <opencv2/imgcodecs.hpp>

#include "goal/depth_image.h"
#include "goal/file_io.h"
#include "goal/goal_outputs.h"
#include "goal/goal_stage.h"
#include "goal/matrix_text.h"
#include "goal/ply_io.h"
#include "tests/goal/goal_test_util.h"

namespace i2a::goal {
namespace {

using testing::SceneBox;

struct Synthetic {
  SceneBox anchor{{0.30, 0.10, 0.80}, {0.16, 0.12, 0.10}, 0.3, {200, 40, 30}, 1, true};
  // The action object: an L of two boxes (no symmetry), one colour.
  std::vector<SceneBox> action;
  std::vector<SceneBox> placed;   // the action object in the imagined goal
  RigidTransform t_true;          // world, origin convention: action -> placed
  testing::SyntheticView view;
  PointCloud model;               // reconstruction frame, box-centred, scale 1/k
  double k = 0.37;                // reconstruction units -> metres
  RigidTransform pose_world;      // world <- (model * k)
  GoalInputs in;

  Synthetic() {
    // An upright block with a low foot to one side, both standing on the table.
    const SceneBox block{{0.22, -0.18, 0.78}, {0.05, 0.10, 0.06}, -0.4, {235, 235, 235}, 2, false};
    SceneBox foot = block;
    foot.size = {0.05, 0.05, 0.02};
    foot.center = block.center + axis_angle(Eigen::Vector3d::UnitZ(), block.yaw) * Eigen::Vector3d(0.05, 0.025, -0.02);
    action = {block, foot};
    // On the anchor's top (z = 0.85), turned by 1 rad about the vertical.
    t_true.R = axis_angle(Eigen::Vector3d::UnitZ(), 1.0);
    t_true.t = Eigen::Vector3d(0.31, 0.09, 0.85 + 0.03) - t_true.R * action[0].center;
    for (SceneBox b : action) {
      b.center = t_true.apply(b.center);
      b.yaw += 1.0;
      placed.push_back(b);
    }
    view = testing::render_view({anchor, action[0], action[1]}, 256);
    // Imagined foreground in the world: anchor surface and placed action box.
    PointCloud world;
    const auto add = [&world](const SceneBox& b, double step) {
      PointCloud s = testing::box_surface(b.size, step);
      const RigidTransform place{axis_angle(Eigen::Vector3d::UnitZ(), b.yaw), b.center};
      for (size_t i = 0; i < s.size(); ++i) world.push_back(place.apply(s.points[i]), b.face_colors ? s.colors[i] : b.color);
    };
    add(anchor, 0.002);
    for (const SceneBox& b : placed) add(b, 0.002);
    // Reconstruction frame: rotated by Q, shrunk by k, centred on its box.
    const Eigen::Matrix3d q = axis_angle(Eigen::Vector3d(0.3, -0.8, 0.5), 2.1);
    const Eigen::Vector3d cw = compute_centroid(world.points);
    model.colors = world.colors;
    for (const Eigen::Vector3d& x : world.points) model.points.push_back(q * (x - cw) / k);
    const Eigen::Vector3d m0 = compute_aabb(model.points).center();
    for (Eigen::Vector3d& m : model.points) m -= m0;
    pose_world = RigidTransform{q.transpose(), cw + k * (q.transpose() * m0)};

    in.rgb_bgr = view.rgb_bgr;
    in.depth = view.depth;
    in.intrinsics = view.k;
    in.camera_to_world = testing::rlbench_extrinsic();
    in.anchor_mask = mask_from_image(view.label == 1, 256, 256, "anchor", "anchor mask").value();
    in.object_cloud = model;
    in.size = 256;
    // scale2 such that the release's bounding-box rule yields exactly k.
    in.scale2 = 1.0;
    GoalResult probe;
    EXPECT_TRUE(assemble_goal(in, RigidTransform{}, cv::Mat(), GoalOptions{}, &probe).is_ok());
    in.scale2 = k / probe.scale;
  }
  RigidTransform pose_camera() const { return testing::rlbench_extrinsic().inverse() * pose_world; }
  GoalInputs given() const {
    GoalInputs g = in;
    g.anchor_pose = pose_camera();
    g.action_mask = mask_from_image(view.label == 2, 256, 256, "action", "action mask").value();
    return g;
  }
};

// T_obj's error against the truth, in the policy's convention.
void expect_t_obj_close(const GoalResult& r, const RigidTransform& truth, double deg, double metres) {
  const RigidTransform want = to_centroid_convention(truth, r.initial_centroid);
  EXPECT_LT(rotation_angle_between(r.t_obj.R, want.R) * 180.0 / M_PI, deg);
  EXPECT_LT((r.t_obj.t - want.t).norm(), metres) << "t_obj t " << r.t_obj.t.transpose() << " want " << want.t.transpose();
}

// Fraction of the analytic goal view's object pixels where the rendered goal
// xyz lies within `tol` of the analytic surface.
double goal_view_agreement(const Synthetic& s, const GoalResult& r, double tol) {
  const testing::SyntheticView goal = testing::render_view({s.anchor, s.placed[0], s.placed[1]}, 256);
  const RigidTransform ext = testing::rlbench_extrinsic();
  size_t total = 0, close = 0;
  for (int v = 0; v < 256; ++v) {
    for (int u = 0; u < 256; ++u) {
      if (goal.label.at<uint8_t>(v, u) == 0) continue;
      ++total;
      const Eigen::Vector3d want = ext.apply(goal.k.backproject(u, v, goal.depth.at<double>(v, u)));
      const cv::Vec3f g = r.goal_image.xyz.at<cv::Vec3f>(v, u);
      close += (Eigen::Vector3d(g[0], g[1], g[2]) - want).norm() < tol;
    }
  }
  return total ? static_cast<double>(close) / static_cast<double>(total) : 0.0;
}

TEST(GoalStage, SyntheticGivenPoseAndMaskRecoversTobjAndTheGoalView) {
  const Synthetic s;
  Result<GoalResult> r = run_goal_stage(s.given(), GoalOptions{});
  ASSERT_TRUE(r.is_ok()) << r.status().message();
  EXPECT_NEAR(r.value().scale, s.k, 1e-9);
  expect_t_obj_close(r.value(), s.t_true, 1.0, 0.002);
  EXPECT_GT(r.value().t_obj_fit.fitness, 0.9);
  // The goal view: with the depth test the rendered surfaces are the
  // analytic ones; the release's last-point-wins projection shows hidden
  // faces through the visible ones.
  const double ours = goal_view_agreement(s, r.value(), 0.006);
  GoalOptions release;
  release.depth_test = false;
  Result<GoalResult> rr = run_goal_stage(s.given(), release);
  ASSERT_TRUE(rr.is_ok());
  const double theirs = goal_view_agreement(s, rr.value(), 0.006);
  std::printf("goal view agreement: depth test %.3f, release (no depth test) %.3f\n", ours, theirs);
  EXPECT_GT(ours, 0.9);
  EXPECT_LT(theirs, ours - 0.1);
  // The action box left its initial place: none of its colour remains there
  // (outside where the placed box now is).
  const testing::SyntheticView goal = testing::render_view({s.anchor, s.placed[0], s.placed[1]}, 256);
  int leftover = 0;
  for (int v = 0; v < 256; ++v) {
    for (int u = 0; u < 256; ++u) {
      if (s.view.label.at<uint8_t>(v, u) != 2 || goal.label.at<uint8_t>(v, u) != 0) continue;
      const cv::Vec3b c = r.value().goal_image.rgb.at<cv::Vec3b>(v, u);
      leftover += c == cv::Vec3b(s.action[0].color[0], s.action[0].color[1], s.action[0].color[2]);
    }
  }
  EXPECT_EQ(leftover, 0);
  // Goal cloud = background + the whole posed foreground, in the world frame.
  EXPECT_EQ(r.value().goal_cloud.size(), r.value().background_points + s.model.size());
}

TEST(GoalStage, SyntheticEstimatesPoseAndActionObjectWhenNotGiven) {
  const Synthetic s;
  Result<GoalResult> r = run_goal_stage(s.in, GoalOptions{});
  ASSERT_TRUE(r.is_ok()) << r.status().message();
  EXPECT_FALSE(r.value().anchor_pose_given);
  EXPECT_FALSE(r.value().action_mask_given);
  // The proposal is the action box.
  const cv::Mat truth = s.view.label == 2;
  const int inter = cv::countNonZero(r.value().action_mask & (truth / 255));
  const double iou = inter / static_cast<double>(cv::countNonZero(truth) + cv::countNonZero(r.value().action_mask) - inter);
  EXPECT_GT(iou, 0.8);
  std::printf("proposal %d px, truth %d px, iou %.3f, candidates %zu chosen %d\n", cv::countNonZero(r.value().action_mask), cv::countNonZero(truth), iou, r.value().candidates.size(), r.value().chosen_candidate);
  for (const auto& [scale, f] : r.value().scale_sweep) std::printf("  scale %.4f (k x %.3f): F %.3f\n", scale, scale / s.k, f);
  std::printf("anchor fit %.3f, silhouette precision %.3f\n", r.value().anchor_fit.fitness, r.value().anchor_silhouette_precision);
  // The estimated scale and pose put the anchor where it is.
  EXPECT_NEAR(r.value().scale / s.k, 1.0, 0.1);
  const RigidTransform pose_err = r.value().anchor_pose * s.pose_camera().inverse();
  std::printf("anchor pose error: %.2f deg, %.2f mm at the anchor\n", rotation_angle(pose_err.R) * 180 / M_PI,
              (pose_err.apply(s.pose_camera().t) - s.pose_camera().t).norm() * 1000);
  EXPECT_LT(rotation_angle(pose_err.R) * 180 / M_PI, 2.0);
  expect_t_obj_close(r.value(), s.t_true, 3.0, 0.01);
}

TEST(GoalStage, DeterministicForOneAndTwoThreads) {
  const Synthetic s;
  GoalOptions one, two;
  one.threads = 1;
  two.threads = 2;
  Result<GoalResult> a = run_goal_stage(s.in, one), b = run_goal_stage(s.in, two);
  ASSERT_TRUE(a.is_ok() && b.is_ok());
  EXPECT_EQ(a.value().t_obj.matrix(), b.value().t_obj.matrix());
  EXPECT_EQ(a.value().anchor_pose.matrix(), b.value().anchor_pose.matrix());
  EXPECT_EQ(cv::norm(a.value().goal_image.xyz, b.value().goal_image.xyz, cv::NORM_INF), 0.0);
}

TEST(GoalStage, BadInputsAreNamedErrors) {
  const Synthetic s;
  GoalInputs bad = s.given();
  bad.anchor_mask.mask = cv::Mat::zeros(128, 128, CV_8UC1);
  Result<GoalResult> r = run_goal_stage(bad, GoalOptions{});
  ASSERT_FALSE(r.is_ok());
  EXPECT_NE(r.status().message().find("anchor mask is not a CV_8UC1 mask of the image's size"), std::string::npos) << r.status().message();

  bad = s.given();
  bad.anchor_pose->R *= 1.2;
  r = run_goal_stage(bad, GoalOptions{});
  ASSERT_FALSE(r.is_ok());
  EXPECT_NE(r.status().message().find("not a rigid transform"), std::string::npos);

  bad = s.given();
  bad.object_cloud.points.assign(bad.object_cloud.size(), Eigen::Vector3d(1, 2, 3));
  r = run_goal_stage(bad, GoalOptions{});
  ASSERT_FALSE(r.is_ok());
  EXPECT_NE(r.status().message().find("object cloud: all points coincide"), std::string::npos) << r.status().message();

  bad = s.given();
  bad.object_cloud.colors.clear();
  EXPECT_FALSE(run_goal_stage(bad, GoalOptions{}).is_ok());

  bad = s.given();
  bad.anchor_mask.mask = cv::Mat::zeros(256, 256, CV_8UC1);
  bad.anchor_mask.mask.at<uint8_t>(0, 0) = 1;  // one pixel: the far plane behind the table
  r = run_goal_stage(bad, GoalOptions{});
  ASSERT_FALSE(r.is_ok());
  EXPECT_NE(r.status().message().find("anchor mask covers 1 pixels with depth"), std::string::npos) << r.status().message();

  bad = s.given();
  bad.scale2 = -1.0;
  EXPECT_FALSE(run_goal_stage(bad, GoalOptions{}).is_ok());
  bad = s.given();
  bad.depth = bad.depth(cv::Rect(0, 0, 100, 100)).clone();
  EXPECT_FALSE(run_goal_stage(bad, GoalOptions{}).is_ok());
}

// --- the i2a CLI -----------------------------------------------------------

std::string i2a_binary() {
  const std::string p = testing::build_dir() + "/bin/i2a";
  return std::filesystem::exists(p) ? p : "";
}

struct CliFiles {
  std::filesystem::path dir;
  explicit CliFiles(const Synthetic& s, const std::string& name) {
    dir = std::filesystem::temp_directory_path() / ("i2a_goal_cli_" + name + "_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    cv::imwrite((dir / "rgb.png").string(), s.view.rgb_bgr);
    cv::imwrite((dir / "depth.png").string(), encode_rlbench_depth(s.view.depth));
    cv::imwrite((dir / "anchor.png").string(), s.view.label == 1);
    cv::imwrite((dir / "action.png").string(), s.view.label == 2);
    cv::imwrite((dir / "empty.png").string(), cv::Mat::zeros(256, 256, CV_8UC1));
    std::ofstream((dir / "cloud.ply").string(), std::ios::binary) << serialize_ply(s.model);
    std::ofstream((dir / "pose.txt").string()) << format_matrix4(s.pose_camera().matrix());
    Eigen::Matrix4d scaled = s.pose_camera().matrix();
    scaled.topLeftCorner<3, 3>() *= 2.0;
    std::ofstream((dir / "scaled_pose.txt").string()) << format_matrix4(scaled);
    std::ofstream((dir / "extrinsic.txt").string()) << format_matrix4(testing::rlbench_extrinsic().matrix());
  }
  ~CliFiles() { std::filesystem::remove_all(dir); }
  std::string cmd(const Synthetic& s, const std::string& action, const std::string& pose, const std::string& out) const {
    char k[160];
    std::snprintf(k, sizeof k, "%.17g,%.17g,%.17g,%.17g", s.view.k.fx, s.view.k.fy, s.view.k.cx, s.view.k.cy);
    char s2[40];
    std::snprintf(s2, sizeof s2, "%.17g", s.in.scale2);
    const std::string d = dir.string() + "/";
    return i2a_binary() + " goal --rgb " + d + "rgb.png --depth " + d + "depth.png --depth-encoding rlbench --intrinsics " + k +
           " --extrinsic " + d + "extrinsic.txt --anchor-mask " + d + "anchor.png --action-mask " + d + action + " --object-cloud " + d +
           "cloud.ply --anchor-pose " + d + pose + " --scale2 " + s2 + " --size 128 --out " + d + out + " > " + d + out + ".log 2>&1";
  }
};

TEST(GoalCli, WritesAllOutputsOrNone) {
  if (i2a_binary().empty()) GTEST_SKIP() << "i2a binary not built (I2A_BUILD_DIR/bin/i2a)";
  const Synthetic s;
  const CliFiles f(s, "ok");
  ASSERT_EQ(std::system(f.cmd(s, "action.png", "pose.txt", "out").c_str()), 0);
  for (const char* name : {"goal_rgb.png", "goal_xyz.npy", "goal_cloud.ply", "t_obj.txt", "report.json", "action_mask.png"}) {
    EXPECT_TRUE(std::filesystem::exists(f.dir / "out" / name)) << name;
  }
  Result<Eigen::Matrix4d> t = read_matrix4((f.dir / "out" / "t_obj.txt").string());
  ASSERT_TRUE(t.is_ok());
  EXPECT_LT(rotation_angle_between(t.value().topLeftCorner<3, 3>(), s.t_true.R) * 180.0 / M_PI, 1.0);
  const cv::Mat rgb = cv::imread((f.dir / "out" / "goal_rgb.png").string(), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(rgb.cols, 128);
  // Failures leave nothing behind: not the outputs, not their temporaries.
  for (const auto& [action, pose, out] : {std::tuple{"empty.png", "pose.txt", "bad1"}, std::tuple{"action.png", "scaled_pose.txt", "bad2"}}) {
    EXPECT_NE(std::system(f.cmd(s, action, pose, out).c_str()), 0) << out;
    EXPECT_FALSE(std::filesystem::exists(f.dir / out)) << out << " exists after a failed run";
    std::string msg;
    EXPECT_TRUE(read_file_bytes((f.dir / (std::string(out) + ".log")).string(), 1 << 20, &msg).is_ok());
    EXPECT_NE(msg.find(out == std::string("bad1") ? "mask is empty" : "not orthonormal"), std::string::npos) << msg;
  }
}

// --- the shared RLBench tasks -------------------------------------------------

// Where each task's action object is in the initial scene and where the
// imagined goal puts it (world frame, metres): centroids of the action
// object's observed points, before and after T_obj. Read off this stage's
// outputs after each was checked by eye (initial view with the action mask,
// goal view with the moved object drawn in; docs/goal.md); to the nearest
// centimetre, so a wrong object (the knife block's wire stand instead of the
// knife: 29 cm away) or a wrong destination (stack_cups' cup put inside the
// red one, upside-down stack: 6 cm) fails the test. `doubtful` is whether
// the stage warns about T_obj: only stack_cups, whose imagined blue cup is
// mostly hidden inside the red one, so that only 70 % of the purple cup
// fits it.
struct ExpectedMotion {
  const char* task;
  Eigen::Vector3d from, to;
  bool doubtful;
};

const std::vector<ExpectedMotion>& expected_motions() {
  static const std::vector<ExpectedMotion> k = {
      {"phone_on_base", {0.23, -0.09, 0.80}, {0.27, 0.13, 0.84}, false},
      {"place_cups", {0.50, 0.03, 0.80}, {0.30, -0.30, 0.85}, false},
      {"put_knife_in_knife_block", {0.26, -0.04, 0.78}, {0.27, 0.28, 0.88}, false},
      {"put_plate_in_colored_dish_rack", {0.14, -0.14, 0.81}, {0.39, -0.10, 0.92}, false},
      {"put_toilet_roll_on_stand", {0.25, 0.03, 0.92}, {0.01, -0.21, 0.93}, false},
      {"stack_cups", {0.34, -0.08, 0.84}, {0.25, 0.01, 0.86}, true},
      {"stack_wine", {0.37, -0.34, 0.87}, {0.31, 0.18, 0.85}, false},
  };
  return k;
}

TEST(GoalStage, SevenRlbenchTasksFromTheSharedDataAlone) {
  const std::string dir = testing::rlbench_dir();
  if (dir.empty()) GTEST_SKIP() << "shared RLBench data not found (set I2A_SHARED_DIR to the shared folder)";
  int produced = 0, agreeing = 0, placed = 0;
  for (const testing::RlbenchTask& t : testing::rlbench_tasks()) {
    GoalInputs in;
    in.rgb_bgr = cv::imread(dir + "/image/rgb/" + t.rgb + ".png", cv::IMREAD_COLOR);
    Result<cv::Mat> depth = load_depth(dir + "/image/depth/" + t.depth + ".png", DepthEncoding::kRlbench);
    ASSERT_TRUE(depth.is_ok()) << depth.status().message();
    in.depth = depth.value();
    in.intrinsics = rlbench_front_intrinsics(in.depth.cols);
    in.camera_to_world = testing::rlbench_extrinsic();
    Result<MaskImage> m = load_mask(dir + "/imagined/" + t.task + "/ref/rgb_segmented.png", in.depth.cols, in.depth.rows, "anchor mask");
    ASSERT_TRUE(m.is_ok()) << m.status().message();
    in.anchor_mask = m.value();
    Result<PointCloud> cloud = read_ply(dir + "/imagined/" + t.task + "/pcd.ply");
    ASSERT_TRUE(cloud.is_ok());
    in.object_cloud = cloud.value();
    in.scale2 = t.scale2;
    in.size = 256;
    Result<GoalResult> r = run_goal_stage(in, GoalOptions{});
    if (!r.is_ok()) {
      std::printf("%-32s FAILED: %s\n", t.task, r.status().message().c_str());
      continue;
    }
    ++produced;
    const GoalResult& g = r.value();
    // Where does T_obj take the initial action object in the goal image?
    // Onto pixels the imagined foreground won, for T_obj and the goal image
    // to tell the same story.
    const RigidTransform motion = to_origin_convention(g.t_obj, g.initial_centroid);
    const Intrinsics k = in.intrinsics.scaled(256.0 / in.depth.cols);
    const RigidTransform w2c = in.camera_to_world.inverse();
    size_t on = 0, all = 0;
    for (int v = 0; v < g.action_mask.rows; ++v) {
      for (int u = 0; u < g.action_mask.cols; ++u) {
        if (!g.action_mask.at<uint8_t>(v, u)) continue;
        const Eigen::Vector3d w = in.camera_to_world.apply(in.intrinsics.backproject(u, v, in.depth.at<double>(v, u)));
        const auto px = k.project(w2c.apply(motion.apply(w)), 256, 256);
        ++all;
        if (!px) continue;
        const int64_t win = g.goal_image.winner[static_cast<size_t>(px->y()) * 256 + static_cast<size_t>(px->x())];
        on += win >= static_cast<int64_t>(g.background_points);
      }
    }
    const double frac = all ? static_cast<double>(on) / static_cast<double>(all) : 0.0;
    const double filled = static_cast<double>(g.goal_image.filled) / (256.0 * 256.0);
    const auto e = std::find_if(expected_motions().begin(), expected_motions().end(), [&](const ExpectedMotion& x) { return x.task == std::string(t.task); });
    ASSERT_NE(e, expected_motions().end()) << t.task;
    const Eigen::Vector3d to = g.initial_centroid + g.t_obj.t;
    const double from_err = (g.initial_centroid - e->from).norm(), to_err = (to - e->to).norm();
    const bool as_checked = from_err < 0.03 && to_err < 0.03;
    std::printf("%-32s filled %.3f  anchor fit %.3f  T_obj fit %.3f (colour %.2f)  rot %.1f deg  t %.3f m  on imagined object %.2f  "
                "object %.3f m / destination %.3f m from the checked ones%s; verdict %s\n",
                t.task, filled, g.anchor_fit.fitness, g.t_obj_fit.fitness, g.t_obj_fit.color_agreement, rotation_angle(g.t_obj.R) * 180 / M_PI,
                g.t_obj.t.norm(), frac, from_err, to_err, g.t_obj_warnings.empty() ? "" : "  (T_obj doubtful)", verdict_name(g.t_obj_verdict));
    for (const std::string& why : g.t_obj_reasons) std::printf("    %s\n", why.c_str());
    for (const std::string& note : g.t_obj_notes) std::printf("    note: %s\n", note.c_str());
    // The goal stage's doubts always reach the verdict, with their reasons.
    if (!g.t_obj_warnings.empty()) {
      EXPECT_NE(g.t_obj_verdict, RegistrationVerdict::kConfident) << t.task;
    }
    EXPECT_EQ(g.t_obj_verdict == RegistrationVerdict::kConfident, g.t_obj_reasons.empty()) << t.task;
    // report.json carries the same verdict.
    const std::string report = goal_report_json(in, g, GoalProvenance{}, "");
    EXPECT_NE(report.find(std::string("\"verdict\":\"") + verdict_name(g.t_obj_verdict) + "\""), std::string::npos) << t.task;
    EXPECT_GT(filled, 0.9) << t.task;
    agreeing += frac >= 0.5;
    EXPECT_EQ(!g.t_obj_warnings.empty(), e->doubtful) << t.task;
    EXPECT_TRUE(as_checked) << t.task << ": the action object or its destination moved from the ones checked by eye";
    placed += as_checked;
  }
  EXPECT_EQ(produced, 7);
  EXPECT_EQ(agreeing, 7);
  std::printf("right (object and destination as checked by eye): %d of 7\n", placed);
  EXPECT_EQ(placed, 7);
}

}  // namespace
}  // namespace i2a::goal
