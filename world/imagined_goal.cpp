#include "world/imagined_goal.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <opencv2/imgcodecs.hpp>

#include "common/npy.h"
#include "common/splitmix64.h"
#include "goal/matrix_text.h"
#include "goal/ply_io.h"
#include "world/front_camera.h"

namespace i2a::world {
namespace {

using V = Eigen::Vector3d;

V local_normal(const Shape& s, const V& p) {
  constexpr double e = 1e-5;
  V g;
  for (int k = 0; k < 3; ++k) {
    V a = p, b = p;
    a[k] += e;
    b[k] -= e;
    g[k] = signed_distance(s, a) - signed_distance(s, b);
  }
  const double n = g.norm();
  return n > 0.0 ? V(g / n) : V::UnitZ();
}

Rgb jitter(SplitMix64& r, const Rgb& c, int amount) {
  if (amount <= 0) return c;
  Rgb out;
  for (int k = 0; k < 3; ++k) {
    const int d = static_cast<int>(r.below(static_cast<size_t>(2 * amount + 1))) - amount;
    out[k] = static_cast<uint8_t>(std::clamp(static_cast<int>(c[k]) + d, 0, 255));
  }
  return out;
}

goal::MaskImage mask_of(const RenderedView& v, int id) {
  goal::MaskImage m;
  m.mask = cv::Mat::zeros(v.size, v.size, CV_8UC1);
  for (int i = 0; i < v.size * v.size; ++i) {
    if (v.id[i] == id) {
      m.mask.data[i] = 1;
      ++m.count;
    }
  }
  m.source_width = m.source_height = v.size;
  return m;
}

std::string number(double x) {
  char buf[40];
  std::snprintf(buf, sizeof(buf), "%.17g", x);
  return buf;
}

Status write_text(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
  f.close();
  if (!f) return Status::error("cannot write '" + path + "'");
  return Status::ok();
}

Status write_image(const std::string& path, const cv::Mat& m) {
  if (!cv::imwrite(path, m)) return Status::error("cannot write image '" + path + "'");
  return Status::ok();
}

}  // namespace

Result<ImaginedGoal> make_imagined_goal(const Scene& scene, const RenderedView& initial, const Renderer& renderer,
                                        const ImaginedGoalOptions& options) {
  if (!(options.missing >= 0.0 && options.missing <= 0.9)) return Status::error("imagined goal: missing fraction must be in [0, 0.9]");
  if (!(options.position_noise >= 0.0) || !(options.yaw_noise >= 0.0) || options.colour_jitter < 0 || options.colour_jitter > 255) {
    return Status::error("imagined goal: noise levels must be non-negative (colour jitter <= 255)");
  }
  if (initial.size < 8 || initial.id.size() != static_cast<size_t>(initial.size) * initial.size) return Status::error("imagined goal: initial view is not a rendered view");
  SplitMix64 r(options.seed * 0x9e3779b97f4a7c15ULL + scene.index * 0xc2b2ae3d27d4eb4fULL + scene.seed);
  ImaginedGoal g;
  g.imagined = scene.goal_configuration();
  Object& action = g.imagined.objects[scene.task.action];
  action.pose.translation() += V(options.position_noise * r.normal(), options.position_noise * r.normal(), 0.0);
  action.pose.linear() = Eigen::AngleAxisd(options.yaw_noise * r.normal(), V::UnitZ()).toRotationMatrix() * action.pose.linear();
  g.imagined_t_obj = action.pose * scene.objects[scene.task.action].pose.inverse();

  // The generator's picture.
  g.picture = renderer.make_view();
  renderer.render(g.imagined, nullptr, &g.picture);
  for (int i = 0; i < g.picture.size * g.picture.size; ++i) {
    Rgb c = {g.picture.rgb[3 * i], g.picture.rgb[3 * i + 1], g.picture.rgb[3 * i + 2]};
    c = jitter(r, c, options.colour_jitter);
    const bool drop = options.missing > 0.0 && r.uniform() < options.missing;
    for (int k = 0; k < 3; ++k) g.picture.rgb[3 * i + k] = drop ? 0 : c[k];
  }

  // The "reconstruction": both objects' surfaces in the anchor's frame.
  const Object& anchor = g.imagined.objects[scene.task.anchor];
  const Eigen::Isometry3d anchor_inv = anchor.pose.inverse();
  std::vector<V> points;
  std::vector<goal::Rgb8> colours;
  for (int which : {scene.task.anchor, scene.task.action}) {
    const Object& o = g.imagined.objects[which];
    const Eigen::Isometry3d to_anchor = anchor_inv * o.pose;
    for (const V& s : surface_samples(o.shape, options.cloud_spacing)) {
      const bool drop = options.missing > 0.0 && r.uniform() < options.missing;
      const Rgb c = jitter(r, shade_color(o.color, o.pose.linear() * local_normal(o.shape, s)), options.colour_jitter);
      if (drop) continue;
      points.push_back(to_anchor * s);
      colours.push_back({c[0], c[1], c[2]});
    }
  }
  if (points.size() < 100) return Status::error("imagined goal: the reconstruction kept " + std::to_string(points.size()) + " points, need 100");
  const goal::Aabb box = goal::compute_aabb(points);
  const V centre = box.center();
  g.true_scale = box.extent().maxCoeff();
  g.inputs.object_cloud.points.reserve(points.size());
  for (const V& p : points) g.inputs.object_cloud.points.push_back((p - centre) / g.true_scale);
  g.inputs.object_cloud.colors = colours;

  // The initial view as the goal stage reads it.
  const int n = initial.size;
  g.inputs.rgb_bgr = cv::Mat(n, n, CV_8UC3);
  g.inputs.depth = cv::Mat(n, n, CV_64FC1);
  for (int i = 0; i < n * n; ++i) {
    for (int k = 0; k < 3; ++k) g.inputs.rgb_bgr.data[3 * i + k] = initial.rgb[3 * i + 2 - k];
    g.inputs.depth.ptr<double>()[i] = static_cast<double>(initial.depth[i]);
  }
  g.inputs.far_plane = 0.0;
  g.inputs.intrinsics = front_intrinsics(n);
  g.inputs.camera_to_world = front_camera_to_world();
  g.inputs.anchor_mask = mask_of(initial, scene.task.anchor);
  g.inputs.action_mask = mask_of(initial, scene.task.action);
  if (g.inputs.anchor_mask.count < 10 || g.inputs.action_mask->count < 10) {
    return Status::error("imagined goal: scene " + std::to_string(scene.index) + ": anchor or action object hidden in the initial view (" +
                         std::to_string(g.inputs.anchor_mask.count) + " and " + std::to_string(g.inputs.action_mask->count) + " pixels)");
  }
  Eigen::Isometry3d model_to_world = anchor.pose * Eigen::Translation3d(centre);
  const goal::RigidTransform c2w = g.inputs.camera_to_world;
  goal::RigidTransform model{model_to_world.linear(), model_to_world.translation()};
  g.inputs.anchor_pose = c2w.inverse() * model;
  g.inputs.anchor_pose->R = goal::orthonormalize(g.inputs.anchor_pose->R);
  g.inputs.size = options.policy_size;

  // scale2 such that the release's rule gives the true scale on these masks.
  g.inputs.scale2 = 1.0;
  goal::GoalOptions go;
  go.threads = options.threads;
  goal::GoalResult probe;
  I2A_RETURN_IF_ERROR(goal::assemble_goal(g.inputs, *g.inputs.anchor_pose, g.inputs.action_mask->mask, go, &probe));
  if (!(probe.scale > 0.0)) return Status::error("imagined goal: the scale rule gave no scale");
  g.inputs.scale2 = g.true_scale / probe.scale;
  return g;
}

Result<goal::GoalResult> estimate_goal(const ImaginedGoal& g, const ImaginedGoalOptions& options) {
  goal::GoalOptions go;
  go.threads = options.threads;
  return goal::run_goal_stage(g.inputs, go);
}

std::string goal_command_line(const ImaginedGoal& g, const ImaginedGoalOptions& options, const std::string& out_dir) {
  const goal::Intrinsics& k = g.inputs.intrinsics;
  return "i2a goal --rgb rgb.png --depth depth.npy --depth-encoding m32 --intrinsics " + number(k.fx) + "," + number(k.fy) + "," + number(k.cx) + "," +
         number(k.cy) + " --extrinsic extrinsic.txt --anchor-mask anchor_mask.png --action-mask action_mask.png --object-cloud object_cloud.ply" +
         " --anchor-pose anchor_pose.txt --scale2 " + number(g.inputs.scale2) + " --size " + std::to_string(options.policy_size) + " --threads " +
         std::to_string(options.threads) + " --out " + out_dir;
}

Status write_goal_inputs(const std::string& dir, const ImaginedGoal& g, const ImaginedGoalOptions& options) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return Status::error("cannot create '" + dir + "': " + ec.message());
  const goal::GoalInputs& in = g.inputs;
  I2A_RETURN_IF_ERROR(write_image(dir + "/rgb.png", in.rgb_bgr));
  std::vector<float> depth(static_cast<size_t>(in.depth.rows) * in.depth.cols);
  for (size_t i = 0; i < depth.size(); ++i) depth[i] = static_cast<float>(in.depth.ptr<double>()[i]);
  I2A_RETURN_IF_ERROR(write_npy(dir + "/depth.npy", NpyDtype::kF32, {in.depth.rows, in.depth.cols}, depth.data()));
  cv::Mat anchor = in.anchor_mask.mask * 255, action = in.action_mask->mask * 255;
  I2A_RETURN_IF_ERROR(write_image(dir + "/anchor_mask.png", anchor));
  I2A_RETURN_IF_ERROR(write_image(dir + "/action_mask.png", action));
  I2A_RETURN_IF_ERROR(write_text(dir + "/object_cloud.ply", goal::serialize_ply(in.object_cloud)));
  I2A_RETURN_IF_ERROR(write_text(dir + "/anchor_pose.txt", goal::format_matrix4(in.anchor_pose->matrix())));
  I2A_RETURN_IF_ERROR(write_text(dir + "/extrinsic.txt", goal::format_matrix4(in.camera_to_world.matrix())));
  cv::Mat picture(g.picture.size, g.picture.size, CV_8UC3);
  for (int i = 0; i < g.picture.size * g.picture.size; ++i) {
    for (int k = 0; k < 3; ++k) picture.data[3 * i + k] = g.picture.rgb[3 * i + 2 - k];
  }
  I2A_RETURN_IF_ERROR(write_image(dir + "/imagined_rgb.png", picture));
  return write_text(dir + "/goal_command.txt", goal_command_line(g, options, "goal") + "\n");
}

}  // namespace i2a::world
