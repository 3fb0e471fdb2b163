// Scene construction: table, robot and held-object points taken out, the
// octree of what is left, input errors.
#include "safety/scene.h"

#include <cmath>

#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include "tests/safety/safety_test_util.h"

namespace i2a::safety {
namespace {

using namespace i2a::safety::testing;

TEST(Scene, TableRobotAndObstaclePointsAreSeparated) {
  std::vector<Eigen::Vector3d> cloud;
  add_table(&cloud);
  const size_t table = cloud.size();
  // Points on the arm's own link3 (at the ready pose) and one obstacle box.
  const robot::LinkFrames f = robot::forward_kinematics(robot::kReadyPose, rlbench_default_base());
  for (int i = 0; i < 50; ++i) cloud.push_back(f.link[3] * Eigen::Vector3d(0.05, 0.0, -0.1 - 0.002 * i));
  std::vector<Eigen::Vector3d> box;
  add_box(&box, Eigen::Vector3d(0.4, 0.2, 0.8), Eigen::Vector3d(0.05, 0.05, 0.05), 0.005);
  cloud.insert(cloud.end(), box.begin(), box.end());
  cloud.push_back(Eigen::Vector3d(std::nan(""), 0, 1));
  const Result<Scene> s = Scene::build(cloud, robot::kReadyPose, 0.08, test_scene_options());
  ASSERT_TRUE(s.is_ok()) << s.status().message();
  EXPECT_EQ(s->stats().table, table);
  EXPECT_EQ(s->stats().robot, 50u);
  EXPECT_EQ(s->stats().non_finite, 1u);
  EXPECT_EQ(s->stats().obstacle, box.size());
  EXPECT_FALSE(s->has_held_object());  // the gripper is open
  EXPECT_NE(s->octree(), nullptr);
  EXPECT_NE(s->table(), nullptr);
  EXPECT_EQ(s->wall_count(), 0);
  // 5 mm leaves: a 5 cm box surface covers a few hundred of them.
  EXPECT_GT(s->stats().occupied_leaves, 200u);
  EXPECT_LT(s->stats().occupied_leaves, 1000u);
}

TEST(Scene, OctreeDilationGrowsEveryVoxel) {
  const std::vector<Eigen::Vector3d> one = {Eigen::Vector3d(0.1, 0.1, 0.1)};
  EXPECT_EQ(build_octree(one, 0.01, 0)->getNumLeafNodes(), 1u);
  EXPECT_EQ(build_octree(one, 0.01, 1)->getNumLeafNodes(), 27u);
}

TEST(Scene, BadOptionsAreErrors) {
  SceneOptions o = test_scene_options();
  o.resolution = 0.0;
  EXPECT_FALSE(Scene::build({}, robot::kReadyPose, 0.08, o).is_ok());
  o = test_scene_options();
  o.workspace = WorkspaceBox{Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, -1, 1)};
  const Result<Scene> s = Scene::build({}, robot::kReadyPose, 0.08, o);
  ASSERT_FALSE(s.is_ok());
  EXPECT_NE(s.status().message().find("axis y"), std::string::npos) << s.status().message();
  robot::JointVector q = robot::kReadyPose;
  q[0] = std::nan("");
  EXPECT_FALSE(Scene::build({}, q, 0.08, test_scene_options()).is_ok());
  o = test_scene_options();
  o.held = HeldObjectSource::kGiven;
  EXPECT_FALSE(Scene::build({}, robot::kReadyPose, 0.04, o).is_ok());
}

TEST(Scene, DefaultBaseIsRlbenchs) {
  const Eigen::Isometry3d b = rlbench_default_base();
  EXPECT_NEAR(b.translation().x(), -0.30, 1e-12);
  EXPECT_NEAR(b.translation().z(), 0.752, 1e-12);
  EXPECT_TRUE(b.linear().isIdentity(1e-12));
}

}  // namespace
}  // namespace i2a::safety
