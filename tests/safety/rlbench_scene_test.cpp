// The check on a real RLBench scene cloud from ../shared (front camera of
// phone_on_base): a chunk above the table is accepted, one that goes down
// into the objects on the table is rejected. Skips when ../shared is absent.
#include <filesystem>
#include <memory>

#include <gtest/gtest.h>

#include "safety/chunk_check.h"
#include "tests/safety/rlbench_cloud.h"
#include "tests/safety/safety_test_util.h"

namespace i2a::safety {
namespace {

using namespace i2a::safety::testing;

TEST(RlbenchScene, ChunksOnARealSceneCloud) {
  const std::string depth = rlbench_dir() + "/image/depth/phone_on_base.png";
  if (!std::filesystem::exists(depth)) GTEST_SKIP() << "no RLBench scene at " << depth << " (../shared absent)";
  const std::vector<Eigen::Vector3d> cloud = rlbench_scene_cloud(depth, 2);
  ASSERT_GT(cloud.size(), 100000u);
  const robot::JointVector q0 = rlbench_scene_q0();
  SceneOptions o = test_scene_options();
  o.robot_filter_margin = 0.06;
  const Result<Scene> scene = Scene::build(cloud, q0, 0.08, o);
  ASSERT_TRUE(scene.is_ok()) << scene.status().message();
  std::printf("scene: %zu points, table %zu, robot %zu, obstacle %zu, %zu leaves\n", scene->stats().input_points,
              scene->stats().table, scene->stats().robot, scene->stats().obstacle, scene->stats().occupied_leaves);
  EXPECT_GT(scene->stats().table, cloud.size() / 3);
  EXPECT_GT(scene->stats().robot, 1000u);
  EXPECT_GT(scene->stats().obstacle, 1000u);
  ChunkChecker checker = ChunkChecker::create(scene.value(), CheckOptions{}).value();
  const std::vector<ChunkPose> above = line_chunk(down_pose(0.1, 0.0, 1.2), down_pose(0.3, 0.1, 1.05), 6);
  const CheckResult free = checker.check(at_rest(q0), 0.08, above);
  EXPECT_TRUE(free.verdict.accepted) << verdict_summary(free.verdict);
  std::vector<ChunkPose> into = above;
  into.push_back(down_pose(0.3, 0.0, 0.78));
  const CheckResult hit = checker.check(at_rest(q0), 0.08, into);
  ASSERT_FALSE(hit.verdict.accepted);
  EXPECT_EQ(hit.verdict.reason, Reason::kCollision) << verdict_summary(hit.verdict);
  EXPECT_EQ(hit.verdict.obstacle_kind, ObstacleKind::kPoint);
  EXPECT_EQ(hit.verdict.chunk_index, 6);
}

}  // namespace
}  // namespace i2a::safety
