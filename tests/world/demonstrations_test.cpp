// Demonstrations on disk: three episodes of seed 4 attempted (episode 1 is
// an on_top scene whose goal-stage T_obj is unusable: it must be left out and
// listed), the written ones read back with the project's
// own readers; shapes and dtypes as documented (docs/world.md), keyframe k's
// action is the state reached at keyframe k + 1, and the goal inputs, read
// back the way `i2a goal` reads them, give the stored T_obj again.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include <unistd.h>

#include "common/npy.h"
#include "goal/depth_image.h"
#include "goal/file_io.h"
#include "goal/goal_stage.h"
#include "goal/mask_image.h"
#include "goal/matrix_text.h"
#include "goal/ply_io.h"
#include "world/demonstrations.h"
#include "world/instructions.h"

#include <opencv2/imgcodecs.hpp>

namespace i2a::world {
namespace {

NpyArray load(const std::string& path) {
  Result<NpyArray> a = read_npy(path);
  EXPECT_TRUE(a.is_ok()) << a.status().message();
  return a.is_ok() ? a.value() : NpyArray{};
}

std::string flag(const std::string& command, const std::string& name) {
  const size_t at = command.find(" " + name + " ");
  if (at == std::string::npos) return "";
  const size_t from = at + name.size() + 2;
  return command.substr(from, command.find_first_of(" \n", from) - from);
}

TEST(Demonstrations, WrittenAsDocumentedAndGoalInputsReproduceTObj) {
  const std::string root = (std::filesystem::temp_directory_path() / ("i2a_world_demos_" + std::to_string(::getpid()))).string();
  std::filesystem::remove_all(root);
  DemonstrationOptions o;
  o.seed = 4;
  o.episodes = 3;
  o.image_size = 64;
  Status st = write_demonstrations(root, o, nullptr);
  ASSERT_TRUE(st.is_ok()) << st.message();
  const NpyArray instructions = load(root + "/instructions.npy");
  EXPECT_EQ(instructions.shape, (std::vector<int64_t>{kInstructionCount, kInstructionTokens, kInstructionWidth}));
  int episodes = 0;
  for (const auto& entry : std::filesystem::directory_iterator(root + "/episodes")) {
    ++episodes;
    const std::string d = entry.path().string();
    const NpyArray rgb = load(d + "/rgb.npy"), xyz = load(d + "/xyz.npy"), action = load(d + "/action.npy"), gripper = load(d + "/gripper.npy");
    EXPECT_EQ(rgb.dtype, NpyDtype::kU8);
    EXPECT_EQ(rgb.shape, (std::vector<int64_t>{6, 3, 64, 64}));
    EXPECT_EQ(xyz.shape, (std::vector<int64_t>{6, 3, 64, 64}));
    EXPECT_EQ(action.shape, (std::vector<int64_t>{6, 8}));
    EXPECT_EQ(gripper.shape, (std::vector<int64_t>{6, 8}));
    EXPECT_EQ(load(d + "/trajectory.npy").shape, (std::vector<int64_t>{6, 16, 8}));
    EXPECT_EQ(load(d + "/goal_rgb.npy").shape, (std::vector<int64_t>{3, 64, 64}));
    EXPECT_EQ(load(d + "/goal_xyz.npy").shape, (std::vector<int64_t>{3, 64, 64}));
    const NpyArray id = load(d + "/instruction.npy");
    ASSERT_EQ(id.dtype, NpyDtype::kI64);
    EXPECT_GE(id.i64()[0], 0);
    EXPECT_LT(id.i64()[0], kInstructionCount);
    // The gripper state at keyframe k+1 is keypose k reached (0.5 mm, 1 mrad: the IK's tolerance).
    const float* a = action.f32();
    const float* g = gripper.f32();
    for (int k = 0; k + 1 < 6; ++k) {
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(a[8 * k + c], g[8 * (k + 1) + c], 5e-4) << d << " keyframe " << k;
      double dot = 0.0;
      for (int c = 3; c < 7; ++c) dot += static_cast<double>(a[8 * k + c]) * static_cast<double>(g[8 * (k + 1) + c]);
      EXPECT_GT(std::abs(dot), 1.0 - 1e-5) << d << " keyframe " << k;
      EXPECT_EQ(a[8 * k + 7], g[8 * (k + 1) + 7]) << "openness after keypose " << k;
    }
    // The goal stage from the files, read as `i2a goal` reads them.
    const std::string in_dir = d + "/goal_inputs";
    std::string command;
    ASSERT_TRUE(goal::read_file_bytes(in_dir + "/goal_command.txt", 1 << 16, &command).is_ok());
    goal::GoalInputs in;
    in.rgb_bgr = cv::imread(in_dir + "/rgb.png", cv::IMREAD_COLOR);
    ASSERT_FALSE(in.rgb_bgr.empty());
    Result<cv::Mat> depth = goal::load_depth(in_dir + "/depth.npy", goal::DepthEncoding::kM32);
    ASSERT_TRUE(depth.is_ok()) << depth.status().message();
    in.depth = depth.value();
    in.far_plane = 0.0;
    Result<goal::Intrinsics> k = goal::parse_intrinsics(flag(command, "--intrinsics"));
    ASSERT_TRUE(k.is_ok());
    in.intrinsics = k.value();
    Result<Eigen::Matrix4d> ext = goal::read_matrix4(in_dir + "/extrinsic.txt");
    ASSERT_TRUE(ext.is_ok());
    ASSERT_TRUE(goal::check_rigid(ext.value(), "extrinsic").is_ok());
    in.camera_to_world = goal::RigidTransform::from_matrix(ext.value());
    in.anchor_mask = goal::load_mask(in_dir + "/anchor_mask.png", in.depth.cols, in.depth.rows, "anchor mask").value();
    in.action_mask = goal::load_mask(in_dir + "/action_mask.png", in.depth.cols, in.depth.rows, "action mask").value();
    in.object_cloud = goal::read_ply(in_dir + "/object_cloud.ply").value();
    in.anchor_pose = goal::RigidTransform::from_matrix(goal::read_matrix4(in_dir + "/anchor_pose.txt").value());
    in.scale2 = std::stod(flag(command, "--scale2"));
    in.size = std::stoi(flag(command, "--size"));
    EXPECT_EQ(in.size, 64);
    goal::GoalOptions go;
    go.threads = std::stoi(flag(command, "--threads"));
    Result<goal::GoalResult> res = goal::run_goal_stage(in, go);
    ASSERT_TRUE(res.is_ok()) << res.status().message();
    const NpyArray t = load(d + "/t_obj.npy");
    const Eigen::Matrix4d m = res.value().t_obj.matrix();
    for (int i = 0; i < 16; ++i) EXPECT_EQ(t.f32()[i], static_cast<float>(m(i / 4, i % 4))) << d << " T_obj entry " << i;
  }
  // Release writes episodes 0 and 2; the ASan build (-O1) only one of them
  // (floating-point differences between the builds reach the expert's
  // borderline plans): the format is what this test is about.
  EXPECT_GE(episodes, 1);
  std::string listing;
  ASSERT_TRUE(goal::read_file_bytes(root + "/dataset.json", 1 << 20, &listing).is_ok());
  EXPECT_NE(listing.find("\"written\":false"), std::string::npos) << "the failed episode is listed";
  EXPECT_FALSE(std::filesystem::exists(root + "/episodes/000001")) << "and not left half-written";
  std::filesystem::remove_all(root);
}

}  // namespace
}  // namespace i2a::world
