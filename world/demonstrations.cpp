#include "world/demonstrations.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <opencv2/imgcodecs.hpp>

#include "common/npy.h"
#include "goal/json_writer.h"
#include "goal/rigid_transform.h"
#include "robot/franka_model.h"
#include "world/instructions.h"
#include "world/policy_observation.h"

namespace i2a::world {
namespace {

constexpr int kTrajectoryMax = 16;

Status write_text(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
  f.close();
  if (!f) return Status::error("cannot write '" + path + "'");
  return Status::ok();
}

Status write_png_rgb(const std::string& path, const uint8_t* rgb, int size) {
  cv::Mat m(size, size, CV_8UC3);
  for (int i = 0; i < size * size; ++i) {
    for (int k = 0; k < 3; ++k) m.data[3 * i + k] = rgb[3 * i + 2 - k];
  }
  if (!cv::imwrite(path, m)) return Status::error("cannot write image '" + path + "'");
  return Status::ok();
}

Eigen::Isometry3d isometry(const goal::RigidTransform& t) {
  Eigen::Isometry3d m = Eigen::Isometry3d::Identity();
  m.linear() = t.R;
  m.translation() = t.t;
  return m;
}

Status write_matrix(const std::string& path, const Eigen::Matrix4d& m) {
  std::array<float, 16> v;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) v[4 * r + c] = static_cast<float>(m(r, c));
  }
  return write_npy(path, NpyDtype::kF32, {4, 4}, v.data());
}

}  // namespace

Result<EpisodeSummary> write_episode(const std::string& dir, uint64_t index, const DemonstrationOptions& options, const Renderer& policy_view,
                                     const Renderer& goal_view) {
  const auto t0 = std::chrono::steady_clock::now();
  EpisodeSummary summary;
  summary.index = index;
  Result<Scene> generated = generate_scene(options.seed, index, options.generator, options.expert);
  if (!generated.is_ok()) return generated.status();
  const Scene& scene = generated.value();
  summary.family = scene.task.family;
  Result<WorldSim> created = WorldSim::create(scene, robot::kReadyPose, robot::kMaxGripperOpening);
  if (!created.is_ok()) return created.status();
  WorldSim& world = created.value();

  // The imagined goal and T_obj.
  ImaginedGoalOptions go = options.goal;
  go.policy_size = options.image_size;
  RenderedView initial = goal_view.make_view();
  const RobotDrawing robot_now = world.drawing();
  goal_view.render(scene, &robot_now, &initial);
  Result<ImaginedGoal> imagined = make_imagined_goal(scene, initial, goal_view, go);
  if (!imagined.is_ok()) return imagined.status();
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return Status::error("cannot create '" + dir + "': " + ec.message());
  // Only whole, successful episodes stay on disk.
  struct RemoveUnlessKept {
    const std::string& dir;
    bool keep = false;
    ~RemoveUnlessKept() {
      std::error_code ignored;
      if (!keep) std::filesystem::remove_all(dir, ignored);
    }
  } guard{dir};
  I2A_RETURN_IF_ERROR(write_goal_inputs(dir + "/goal_inputs", imagined.value(), go));
  Result<goal::GoalResult> estimated = estimate_goal(imagined.value(), go);
  if (!estimated.is_ok()) return estimated.status().with_context("scene " + std::to_string(index) + ": goal stage: ");
  const goal::GoalResult& g = estimated.value();
  const Eigen::Isometry3d known = known_t_obj(scene);
  const Eigen::Isometry3d t_obj = options.known_t_obj ? known : isometry(g.t_obj_origin);
  const Object& action = scene.objects[scene.task.action];
  summary.t_obj_error = pose_error(action, isometry(g.t_obj_origin) * action.pose, scene.goal_pose());

  Result<ExpertPlan> plan = plan_expert(scene, t_obj, options.expert);
  if (!plan.is_ok()) {
    if (options.known_t_obj) return plan.status();
    char why[160];
    std::snprintf(why, sizeof(why), "with the goal stage's T_obj (it puts the object %.1f mm and %.1f deg off its goal): ",
                  summary.t_obj_error.position * 1000.0, summary.t_obj_error.angle * 180.0 / 3.14159265358979323846);
    return plan.status().with_context(why);
  }
  const int n = options.image_size;
  const size_t plane = static_cast<size_t>(n) * n;
  std::vector<uint8_t> rgb(kKeyposeCount * 3 * plane);
  std::vector<float> xyz(kKeyposeCount * 3 * plane);
  RenderedView view = policy_view.make_view();
  const ExecutionResult r = execute_plan(&world, plan.value(), options.expert, options.execution, [&](int k, const WorldSim& w) {
    const RobotDrawing d = w.drawing();
    policy_view.render(w.scene(), &d, &view);
    rgb_planes(view, std::span<uint8_t>(rgb).subspan(static_cast<size_t>(k) * 3 * plane, 3 * plane));
    xyz_planes(view, std::span<float>(xyz).subspan(static_cast<size_t>(k) * 3 * plane, 3 * plane));
    if (k == 0) (void)write_png_rgb(dir + "/front_rgb_0.png", view.rgb.data(), n);
  });
  summary.final_error = r.final_error;
  if (!r.success) {
    summary.error = !r.completed ? r.error : r.failure.kind != FailureKind::kNone ? describe(r.failure) : "object off its goal";
    summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return summary;
  }
  const int64_t K = kKeyposeCount;
  I2A_RETURN_IF_ERROR(write_npy(dir + "/rgb.npy", NpyDtype::kU8, {K, 3, n, n}, rgb.data()));
  I2A_RETURN_IF_ERROR(write_npy(dir + "/xyz.npy", NpyDtype::kF32, {K, 3, n, n}, xyz.data()));
  std::vector<float> action_v, gripper_v, trajectory(K * kTrajectoryMax * 8, 0.0f);
  std::vector<int64_t> lengths;
  for (int k = 0; k < K; ++k) {
    for (float x : plan.value().keyposes[k].as_vector()) action_v.push_back(x);
    for (float x : r.frame_states[k].as_vector()) gripper_v.push_back(x);
    const std::vector<Keypose>& seg = r.segments[k];
    lengths.push_back(static_cast<int64_t>(seg.size()));
    for (size_t i = 0; i < seg.size(); ++i) {
      const std::array<float, 8> v = seg[i].as_vector();
      std::copy(v.begin(), v.end(), trajectory.begin() + (k * kTrajectoryMax + static_cast<int64_t>(i)) * 8);
    }
  }
  I2A_RETURN_IF_ERROR(write_npy(dir + "/action.npy", NpyDtype::kF32, {K, 8}, action_v.data()));
  I2A_RETURN_IF_ERROR(write_npy(dir + "/gripper.npy", NpyDtype::kF32, {K, 8}, gripper_v.data()));
  I2A_RETURN_IF_ERROR(write_npy(dir + "/trajectory.npy", NpyDtype::kF32, {K, kTrajectoryMax, 8}, trajectory.data()));
  I2A_RETURN_IF_ERROR(write_npy(dir + "/trajectory_length.npy", NpyDtype::kI64, {K}, lengths.data()));
  // The goal camera: the goal stage's images at the policy's size.
  std::vector<float> goal_rgb(3 * plane), goal_xyz(3 * plane);
  goal_planes(g.goal_image, n, goal_rgb, goal_xyz);
  I2A_RETURN_IF_ERROR(write_npy(dir + "/goal_rgb.npy", NpyDtype::kF32, {3, n, n}, goal_rgb.data()));
  I2A_RETURN_IF_ERROR(write_npy(dir + "/goal_xyz.npy", NpyDtype::kF32, {3, n, n}, goal_xyz.data()));
  I2A_RETURN_IF_ERROR(write_png_rgb(dir + "/goal_rgb.png", g.goal_image.rgb.data, n));
  I2A_RETURN_IF_ERROR(write_matrix(dir + "/t_obj.npy", g.t_obj.matrix()));
  I2A_RETURN_IF_ERROR(write_matrix(dir + "/t_obj_origin.npy", g.t_obj_origin.matrix()));
  // The known motion in the same (centroid) convention, about the same centroid.
  const goal::RigidTransform known_origin{known.linear(), known.translation()};
  I2A_RETURN_IF_ERROR(write_matrix(dir + "/t_obj_known.npy", goal::to_centroid_convention(known_origin, g.initial_centroid).matrix()));
  const int64_t instruction = scene.task.instruction_id();
  I2A_RETURN_IF_ERROR(write_npy(dir + "/instruction.npy", NpyDtype::kI64, {1}, &instruction));

  goal::JsonWriter j;
  j.begin_object();
  j.key("seed").value(static_cast<int64_t>(options.seed)).key("index").value(static_cast<int64_t>(index));
  j.key("family").value(family_name(scene.task.family)).key("side").value(side_name(scene.task.side));
  j.key("instruction_id").value(instruction).key("instruction_text").value(instruction_text(scene));
  j.key("t_obj_source").value(options.known_t_obj ? "known poses" : "goal stage");
  j.key("goal_stage").begin_object().key("fitness").value(g.t_obj_fit.fitness).key("rmse").value(g.t_obj_fit.rmse);
  j.key("object_error_m").value(summary.t_obj_error.position).key("object_error_rad").value(summary.t_obj_error.angle).end_object();
  j.key("final_error_m").value(r.final_error.position).key("final_error_rad").value(r.final_error.angle);
  j.key("keyposes").begin_array();
  for (int k = 0; k < K; ++k) j.value(keypose_name(k));
  j.end_array();
  j.key("objects").begin_array();
  for (int o = 0; o < scene.object_count; ++o) {
    const Object& ob = scene.objects[o];
    static constexpr const char* kKinds[] = {"box", "cylinder", "cup"};
    j.begin_object().key("shape").value(kKinds[static_cast<int>(ob.shape.kind)]);
    const double dims[4] = {ob.shape.a, ob.shape.b, ob.shape.h, ob.shape.bottom};
    j.key("dims").numbers(dims, 4);
    const Eigen::Matrix4d m = ob.pose.matrix();
    double pose[16];
    for (int k = 0; k < 16; ++k) pose[k] = m(k / 4, k % 4);
    j.key("pose").numbers(pose, 16);
    const double color[3] = {static_cast<double>(ob.color[0]), static_cast<double>(ob.color[1]), static_cast<double>(ob.color[2])};
    j.key("color").numbers(color, 3);
    j.key("role").value(o == scene.task.action ? "action" : o == scene.task.anchor ? "anchor" : "distractor").end_object();
  }
  j.end_array().end_object();
  I2A_RETURN_IF_ERROR(write_text(dir + "/episode.json", j.str() + "\n"));
  summary.written = true;
  guard.keep = true;
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return summary;
}

Status write_demonstrations(const std::string& root, const DemonstrationOptions& options,
                            const std::function<void(int, const EpisodeSummary&)>& progress) {
  if (options.episodes < 1 || options.episodes > 1000000) return Status::error("demonstrations: episode count " + std::to_string(options.episodes) + " outside [1, 1000000]");
  Result<Renderer> policy_view = Renderer::create(options.image_size);
  if (!policy_view.is_ok()) return policy_view.status();
  Result<Renderer> goal_view = Renderer::create(options.goal_view_size);
  if (!goal_view.is_ok()) return goal_view.status();
  std::error_code ec;
  std::filesystem::create_directories(root + "/episodes", ec);
  if (ec) return Status::error("cannot create '" + root + "/episodes': " + ec.message());
  std::vector<float> table;
  for (int id = 0; id < kInstructionCount; ++id) {
    const std::vector<float> e = instruction_embedding(id);
    table.insert(table.end(), e.begin(), e.end());
  }
  I2A_RETURN_IF_ERROR(write_npy(root + "/instructions.npy", NpyDtype::kF32, {kInstructionCount, kInstructionTokens, kInstructionWidth}, table.data()));
  goal::JsonWriter j;
  j.begin_object().key("format").value("i2a-world demonstrations v1").key("seed").value(static_cast<int64_t>(options.seed));
  j.key("image_size").value(options.image_size).key("goal_view_size").value(options.goal_view_size);
  j.key("t_obj_source").value(options.known_t_obj ? "known poses" : "goal stage");
  j.key("perturbation").begin_object().key("position_noise_m").value(options.goal.position_noise).key("yaw_noise_rad").value(options.goal.yaw_noise);
  j.key("colour_jitter").value(options.goal.colour_jitter).key("missing").value(options.goal.missing).end_object();
  j.key("episodes").begin_array();
  for (int i = 0; i < options.episodes; ++i) {
    const uint64_t index = options.first_index + static_cast<uint64_t>(i);
    char name[32];
    std::snprintf(name, sizeof(name), "%06llu", static_cast<unsigned long long>(index));
    Result<EpisodeSummary> s = write_episode(root + "/episodes/" + name, index, options, policy_view.value(), goal_view.value());
    EpisodeSummary summary;
    summary.index = index;
    if (s.is_ok()) summary = s.value();
    else summary.error = s.status().message();
    j.begin_object().key("index").value(static_cast<int64_t>(index)).key("dir").value(summary.written ? std::string("episodes/") + name : "");
    j.key("family").value(family_name(summary.family)).key("written").value(summary.written).key("error").value(summary.error);
    j.key("final_error_m").value(summary.final_error.position).key("seconds").value(summary.seconds).end_object();
    if (progress) progress(i, summary);
  }
  j.end_array().end_object();
  return write_text(root + "/dataset.json", j.str() + "\n");
}

}  // namespace i2a::world
