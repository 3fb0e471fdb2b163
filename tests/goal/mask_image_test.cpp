// Masks: every accepted encoding, resampling of same-aspect masks with
// centre sampling, and the named errors (empty, wrong size, ambiguous RGB).
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "goal/mask_image.h"

namespace i2a::goal {
namespace {

TEST(MaskImage, AlphaGrayAndEqualRgb) {
  cv::Mat rgba(4, 4, CV_8UC4, cv::Scalar(10, 20, 30, 0));
  rgba.at<cv::Vec4b>(1, 2)[3] = 200;
  rgba.at<cv::Vec4b>(2, 2)[3] = 128;  // not above 128: background (the release's rule)
  Result<MaskImage> m = mask_from_image(rgba, 4, 4, "a.png", "anchor mask");
  ASSERT_TRUE(m.is_ok()) << m.status().message();
  EXPECT_EQ(m.value().count, 1u);
  EXPECT_EQ(m.value().mask.at<uint8_t>(1, 2), 1);
  cv::Mat gray(4, 4, CV_8UC1, cv::Scalar(0));
  gray.at<uint8_t>(3, 3) = 255;
  m = mask_from_image(gray, 4, 4, "g.png", "action mask");
  ASSERT_TRUE(m.is_ok());
  EXPECT_EQ(m.value().count, 1u);
  cv::Mat rgb;
  cv::cvtColor(gray, rgb, cv::COLOR_GRAY2BGR);
  m = mask_from_image(rgb, 4, 4, "rgb.png", "action mask");
  ASSERT_TRUE(m.is_ok());
  EXPECT_EQ(m.value().count, 1u);
}

TEST(MaskImage, SameAspectMasksAreResampledByCentreSampling) {
  // A 512-style mask of a 1024 image (x2) and of a 256 image (/2).
  cv::Mat small(4, 4, CV_8UC1, cv::Scalar(0));
  small.at<uint8_t>(1, 1) = 255;
  Result<MaskImage> up = mask_from_image(small, 8, 8, "m.png", "anchor mask");
  ASSERT_TRUE(up.is_ok());
  EXPECT_TRUE(up.value().resampled);
  EXPECT_EQ(up.value().count, 4u);  // one pixel becomes 2x2
  EXPECT_EQ(up.value().mask.at<uint8_t>(3, 3), 1);
  cv::Mat big(12, 12, CV_8UC1, cv::Scalar(0));
  big.at<uint8_t>(4, 4) = 255;  // the centre of output pixel (1, 1) is input pixel (4, 4) at a 3x reduction
  Result<MaskImage> down = mask_from_image(big, 4, 4, "m.png", "anchor mask");
  ASSERT_TRUE(down.is_ok());
  EXPECT_EQ(down.value().mask.at<uint8_t>(1, 1), 1);
}

TEST(MaskImage, NamedErrors) {
  cv::Mat empty(4, 4, CV_8UC1, cv::Scalar(0));
  Result<MaskImage> m = mask_from_image(empty, 4, 4, "e.png", "anchor mask");
  ASSERT_FALSE(m.is_ok());
  EXPECT_NE(m.status().message().find("anchor mask 'e.png': mask is empty"), std::string::npos) << m.status().message();
  cv::Mat wide(4, 6, CV_8UC1, cv::Scalar(255));
  m = mask_from_image(wide, 4, 4, "w.png", "action mask");
  ASSERT_FALSE(m.is_ok());
  EXPECT_NE(m.status().message().find("size 6x4 does not match the image's 4x4"), std::string::npos) << m.status().message();
  cv::Mat colour(4, 4, CV_8UC3, cv::Scalar(255, 0, 0));
  m = mask_from_image(colour, 4, 4, "c.png", "action mask");
  ASSERT_FALSE(m.is_ok());
  EXPECT_NE(m.status().message().find("differing channels"), std::string::npos);
  EXPECT_FALSE(load_mask("/nonexistent.png", 4, 4, "anchor mask").is_ok());
}

}  // namespace
}  // namespace i2a::goal
