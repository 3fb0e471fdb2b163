// Point-image rendering: the nearest point wins with the depth test, the last
// one written without it (the release), empty pixels stay zero.
#include <gtest/gtest.h>

#include "goal/point_image_render.h"

namespace i2a::goal {
namespace {

TEST(PointImageRender, DepthTestKeepsTheNearestPoint) {
  const Intrinsics k{100.0, 100.0, 2.0, 2.0};
  // Two points on the ray of pixel (2, 2): far written first, then near, then far again.
  const std::vector<Eigen::Vector3d> cam = {{0, 0, 2.0}, {0, 0, 1.0}, {0, 0, 3.0}, {0.01, 0.0, 1.0}};
  const std::vector<Eigen::Vector3d> values = {{1, 1, 1}, {2, 2, 2}, {3, 3, 3}, {4, 4, 4}};
  const std::vector<Rgb8> colors = {{10, 0, 0}, {20, 0, 0}, {30, 0, 0}, {40, 0, 0}};
  PointImage z = render_point_image(cam, values, colors, k, 5, 5, true);
  EXPECT_EQ(z.rgb.at<cv::Vec3b>(2, 2)[0], 20);
  EXPECT_EQ(z.xyz.at<cv::Vec3f>(2, 2)[0], 2.0f);
  EXPECT_EQ(z.depth.at<float>(2, 2), 1.0f);
  EXPECT_EQ(z.rgb.at<cv::Vec3b>(2, 3)[0], 40);
  EXPECT_EQ(z.filled, 2u);
  EXPECT_EQ(z.xyz.at<cv::Vec3f>(0, 0), cv::Vec3f(0, 0, 0));
  PointImage last = render_point_image(cam, values, colors, k, 5, 5, false);
  EXPECT_EQ(last.rgb.at<cv::Vec3b>(2, 2)[0], 30);  // the far point drawn last hides the near one
}

TEST(PointImageRender, EqualDepthKeepsTheEarlierPoint) {
  const Intrinsics k{100.0, 100.0, 2.0, 2.0};
  const std::vector<Eigen::Vector3d> cam = {{0, 0, 1.0}, {0, 0, 1.0}};
  const std::vector<Eigen::Vector3d> values = {{1, 0, 0}, {2, 0, 0}};
  const std::vector<Rgb8> colors = {{1, 0, 0}, {2, 0, 0}};
  PointImage z = render_point_image(cam, values, colors, k, 5, 5, true);
  EXPECT_EQ(z.winner[2 * 5 + 2], 0);
}

TEST(PointImageRender, PointsBehindOrOutsideAreDropped) {
  const Intrinsics k{100.0, 100.0, 2.0, 2.0};
  const std::vector<Eigen::Vector3d> cam = {{0, 0, -1.0}, {1.0, 0, 1.0}};
  const std::vector<Eigen::Vector3d> values(2, Eigen::Vector3d::Ones());
  const std::vector<Rgb8> colors(2, Rgb8{255, 255, 255});
  EXPECT_EQ(render_point_image(cam, values, colors, k, 5, 5, true).filled, 0u);
}

}  // namespace
}  // namespace i2a::goal
