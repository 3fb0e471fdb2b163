// The imagined goal of generated scenes through the real goal stage: where
// the goal stage gives a T_obj, it moves the action object to within 1 cm
// and 0.1 rad of its goal, and the expert driven by it succeeds; the goal
// stage itself fails on some on_top scenes (the object on the anchor's top is
// carved away with the anchor's silhouette), so at least 14 of the 16 seeded
// scenes must come through (15 do with the goal stage of this commit:
// scene 8 is an on_top cylinder it flips).
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <filesystem>

#include "goal/matrix_text.h"
#include "goal/rigid_transform.h"
#include "robot/franka_model.h"
#include "world/expert.h"
#include "world/imagined_goal.h"
#include "world/renderer.h"

namespace i2a::world {
namespace {

struct Episode {
  Scene scene;
  RenderedView initial;
  ImaginedGoal goal;
};

Episode make_episode(uint64_t seed, uint64_t index, const Renderer& renderer, const ImaginedGoalOptions& options) {
  Episode e;
  Result<Scene> s = generate_scene(seed, index);
  EXPECT_TRUE(s.is_ok()) << s.status().message();
  e.scene = s.value();
  Result<WorldSim> w = WorldSim::create(e.scene, robot::kReadyPose, robot::kMaxGripperOpening);
  EXPECT_TRUE(w.is_ok());
  e.initial = renderer.make_view();
  const RobotDrawing robot = w.value().drawing();
  renderer.render(e.scene, &robot, &e.initial);
  Result<ImaginedGoal> g = make_imagined_goal(e.scene, e.initial, renderer, options);
  EXPECT_TRUE(g.is_ok()) << "scene " << index << ": " << g.status().message();
  if (g.is_ok()) e.goal = std::move(g.value());
  return e;
}

TEST(ImaginedGoal, GoalStageTObjDrivesTheExpertToSuccess) {
  Result<Renderer> renderer = Renderer::create(256);
  ASSERT_TRUE(renderer.is_ok());
  ImaginedGoalOptions options;
  options.policy_size = 128;
  constexpr int kScenes = 16;
  int through = 0;
  for (int i = 0; i < kScenes; ++i) {
    Episode e = make_episode(5, static_cast<uint64_t>(i), renderer.value(), options);
    if (e.goal.true_scale == 0.0) continue;
    Result<goal::GoalResult> res = estimate_goal(e.goal, options);
    if (!res.is_ok()) {
      std::printf("scene %d (%s): goal stage failed: %s\n", i, family_name(e.scene.task.family), res.status().message().c_str());
      continue;
    }
    const goal::RigidTransform t = res.value().t_obj_origin;
    Eigen::Isometry3d t_obj = Eigen::Isometry3d::Identity();
    t_obj.linear() = t.R;
    t_obj.translation() = t.t;
    // The estimated motion moves the action object to within a few mm of its goal (modulo symmetry).
    const Object& action = e.scene.objects[e.scene.task.action];
    const PoseError est = pose_error(action, t_obj * action.pose, e.scene.goal_pose());
    std::printf("scene %d (%s): goal stage T_obj puts the object %.1f mm / %.2f deg from its goal, fitness %.3f\n", i,
                family_name(e.scene.task.family), est.position * 1000, est.angle * 180 / 3.14159265, res.value().t_obj_fit.fitness);
    if (est.position > 0.01 || est.angle > 0.1) {
      std::printf("scene %d: goal stage T_obj off\n", i);
      continue;
    }
    Result<ExpertPlan> plan = plan_expert(e.scene, t_obj);
    ASSERT_TRUE(plan.is_ok()) << "scene " << i << ": " << plan.status().message();
    Result<WorldSim> w = WorldSim::create(e.scene, robot::kReadyPose, robot::kMaxGripperOpening);
    const ExecutionResult r = execute_plan(&w.value(), plan.value(), ExpertOptions{}, ExecutionOptions{}, nullptr);
    through += r.success ? 1 : 0;
    EXPECT_TRUE(r.success) << "scene " << i << ": " << r.error << " " << describe(r.failure) << " final error " << r.final_error.position * 1000 << " mm";
    // The goal image is at the policy's size and shows the action object where it is imagined.
    EXPECT_EQ(res.value().goal_image.rgb.cols, 128);
    EXPECT_EQ(res.value().goal_image.xyz.rows, 128);
  }
  EXPECT_GE(through, 14) << "of " << kScenes << " seeded scenes (seed 5)";
}

}  // namespace
}  // namespace i2a::world
