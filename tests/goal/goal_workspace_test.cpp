// The goal stage's workspace (goal_workspace.h): a caller that reuses the
// workspace and the result gets the same bits as a fresh call, and its
// later calls allocate no large buffer (counted by a replacement global
// operator new: std::vector's allocations; OpenCV's own images of the
// policy's size are small and not counted).
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "goal/goal_stage.h"
#include "goal/goal_workspace.h"
#include "tests/goal/goal_test_util.h"

namespace {
std::atomic<size_t> g_large_allocations{0};
constexpr size_t kLarge = size_t{1} << 20;
}  // namespace

// The replacement pair is malloc/free by design; GCC, seeing both inlined,
// reports the free of "new" memory as a mismatch.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif
void* operator new(size_t n) {
  if (n >= kLarge) g_large_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, size_t) noexcept { std::free(p); }

namespace i2a::goal {
namespace {

GoalInputs scene() {
  const testing::SyntheticView v = testing::render_view(
      {{{0.30, 0.10, 0.80}, {0.16, 0.12, 0.10}, 0.3, {200, 40, 30}, 1, true}, {{0.22, -0.18, 0.78}, {0.05, 0.10, 0.06}, -0.4, {235, 235, 235}, 2, false}},
      512);
  GoalInputs in;
  in.rgb_bgr = v.rgb_bgr;
  in.depth = v.depth;
  in.intrinsics = v.k;
  in.camera_to_world = testing::rlbench_extrinsic();
  in.anchor_mask = mask_from_image(v.label == 1, 512, 512, "anchor", "anchor mask").value();
  in.object_cloud = testing::box_surface({0.16, 0.12, 0.10}, 0.002);
  in.size = 256;
  return in;
}

TEST(GoalWorkspace, ReuseGivesTheSameBitsAndNoNewLargeBuffers) {
  const GoalInputs in = scene();
  const RigidTransform pose{Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.0, 0.1, 1.2)};
  const cv::Mat action = cv::Mat::zeros(512, 512, CV_8UC1);
  GoalResult fresh;
  ASSERT_TRUE(assemble_goal(in, pose, action, GoalOptions{}, &fresh).is_ok());

  GoalWorkspace ws;
  GoalResult kept;
  ASSERT_TRUE(assemble_goal(in, pose, action, GoalOptions{}, &kept, &ws).is_ok());
  const size_t before = g_large_allocations.load();
  for (int k = 0; k < 3; ++k) ASSERT_TRUE(assemble_goal(in, pose, action, GoalOptions{}, &kept, &ws).is_ok());
  EXPECT_EQ(g_large_allocations.load(), before) << "a reused workspace and result must not allocate large buffers again";
  EXPECT_GE(g_large_allocations.load(), 3u) << "the first call does allocate them (the counter works)";

  EXPECT_EQ(kept.goal_cloud.points, fresh.goal_cloud.points);
  EXPECT_EQ(kept.goal_cloud.colors, fresh.goal_cloud.colors);
  EXPECT_EQ(cv::norm(kept.goal_image.xyz, fresh.goal_image.xyz, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(kept.goal_image.rgb, fresh.goal_image.rgb, cv::NORM_INF), 0.0);
  EXPECT_EQ(kept.background_points, fresh.background_points);
}

TEST(GoalWorkspace, ReuseAcrossDifferentViewsClearsStalePoints) {
  // A second view with fewer valid pixels must not inherit the first's.
  GoalInputs a = scene();
  GoalInputs b = a;
  b.depth = a.depth.clone();
  b.depth(cv::Rect(0, 0, 512, 200)).setTo(0.0);
  const RigidTransform pose{Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.0, 0.1, 1.2)};
  const cv::Mat action = cv::Mat::zeros(512, 512, CV_8UC1);
  GoalWorkspace ws;
  GoalResult ra, rb, fresh;
  ASSERT_TRUE(assemble_goal(a, pose, action, GoalOptions{}, &ra, &ws).is_ok());
  ASSERT_TRUE(assemble_goal(b, pose, action, GoalOptions{}, &rb, &ws).is_ok());
  ASSERT_TRUE(assemble_goal(b, pose, action, GoalOptions{}, &fresh).is_ok());
  EXPECT_EQ(rb.goal_cloud.points, fresh.goal_cloud.points);
  EXPECT_EQ(ws.prepared.scene.cam[0], Eigen::Vector3d::Zero());
}

TEST(GoalWorkspace, HugePageAdviceIsHarmlessOnAnyRange) {
  std::vector<double> v(size_t{3} << 20);
  (void)advise_huge_pages(v.data(), v.size() * sizeof(double));  // accepted or not, never an error
  EXPECT_FALSE(advise_huge_pages(v.data(), 100));                  // no whole huge page inside
}

}  // namespace
}  // namespace i2a::goal
