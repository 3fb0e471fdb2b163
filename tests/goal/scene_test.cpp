// Scene geometry on a synthetic, analytically ray-cast table top: the
// support plane, pixel components, and the action-object proposals (anchor
// and robot removed).
#include <gtest/gtest.h>

#include "goal/object_proposals.h"
#include "goal/scene_points.h"
#include "goal/support_plane.h"
#include "tests/goal/goal_test_util.h"

namespace i2a::goal {
namespace {

using testing::SceneBox;

std::vector<SceneBox> boxes() {
  return {
      {{0.30, 0.10, 0.80}, {0.12, 0.16, 0.10}, 0.3, {200, 40, 30}, 1},   // anchor
      {{0.25, -0.20, 0.78}, {0.05, 0.12, 0.06}, -0.4, {40, 40, 200}, 2},  // action object
      {{-0.30, 0.00, 1.35}, {0.15, 0.15, 1.20}, 0.0, {220, 220, 220}, 3}, // "robot": tall, at the back
  };
}

TEST(Scene, SupportPlaneIsTheTable) {
  const testing::SyntheticView v = testing::render_view(boxes(), 256);
  Result<ScenePoints> s = make_scene_points(v.rgb_bgr, v.depth, v.k, testing::rlbench_extrinsic(), 4.5);
  ASSERT_TRUE(s.is_ok()) << s.status().message();
  Result<PlaneFit> p = fit_support_plane(s.value(), nullptr, PlaneFitOptions{});
  ASSERT_TRUE(p.is_ok()) << p.status().message();
  EXPECT_GT(p.value().plane.normal.z(), 0.9999);
  EXPECT_NEAR(-p.value().plane.offset, 0.75, 1e-4);
  // Same seed, same plane.
  Result<PlaneFit> again = fit_support_plane(s.value(), nullptr, PlaneFitOptions{});
  EXPECT_EQ(again.value().plane.offset, p.value().plane.offset);
}

TEST(Scene, ProposalsFindTheActionObjectAndDropAnchorAndRobot) {
  const testing::SyntheticView v = testing::render_view(boxes(), 256);
  Result<ScenePoints> s = make_scene_points(v.rgb_bgr, v.depth, v.k, testing::rlbench_extrinsic(), 4.5);
  ASSERT_TRUE(s.is_ok());
  Result<PlaneFit> p = fit_support_plane(s.value(), nullptr, PlaneFitOptions{});
  ASSERT_TRUE(p.is_ok());
  const cv::Mat anchor = v.label == 1;
  const ProposalResult r = propose_objects(s.value(), p.value().plane, anchor / 255, ProposalOptions{});
  ASSERT_EQ(r.candidates.size(), 1u);
  EXPECT_GE(r.rejected_robot, 1);
  size_t inter = 0;
  for (size_t i : r.candidates[0].pixels) inter += v.label.data[i] == 2;
  const size_t truth = static_cast<size_t>(cv::countNonZero(v.label == 2));
  const double iou = static_cast<double>(inter) / static_cast<double>(truth + r.candidates[0].pixels.size() - inter);
  EXPECT_GT(iou, 0.9) << "proposal " << r.candidates[0].pixels.size() << " px, truth " << truth << " px";
  EXPECT_NEAR(r.candidates[0].height, 0.06, 0.01);
}

TEST(Scene, MismatchedImagesAreErrors) {
  const testing::SyntheticView v = testing::render_view(boxes(), 64);
  cv::Mat small;
  cv::Mat depth = v.depth(cv::Rect(0, 0, 32, 32)).clone();
  EXPECT_FALSE(make_scene_points(v.rgb_bgr, depth, v.k, testing::rlbench_extrinsic(), 4.5).is_ok());
  cv::Mat f32;
  v.depth.convertTo(f32, CV_32F);
  EXPECT_FALSE(make_scene_points(v.rgb_bgr, f32, v.k, testing::rlbench_extrinsic(), 4.5).is_ok());
}

}  // namespace
}  // namespace i2a::goal
