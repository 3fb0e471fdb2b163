// Depth decoding and back-projection agree bit for bit with the release's
// numpy formulas: on a synthetic fixture made by tests/goal/make_fixtures.py
// and, when the shared data is present, on the seven RLBench depth images
// (compared through xxh64 hashes the same script recorded).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include <opencv2/imgcodecs.hpp>
#include <xxhash.h>

#include "common/npy.h"
#include "goal/camera.h"
#include "goal/depth_image.h"
#include "goal/file_io.h"
#include "tests/goal/goal_test_util.h"

namespace i2a::goal {
namespace {

std::string fixture(const std::string& name) { return testing::source_dir() + "/fixtures/goal/" + name; }

// Camera points (H, W, 3) float64, row-major, the release's formula.
std::vector<double> backproject_all(const cv::Mat& depth, const Intrinsics& k) {
  std::vector<double> out;
  out.reserve(static_cast<size_t>(depth.rows) * static_cast<size_t>(depth.cols) * 3);
  for (int v = 0; v < depth.rows; ++v) {
    for (int u = 0; u < depth.cols; ++u) {
      const Eigen::Vector3d p = k.backproject(u, v, depth.at<double>(v, u));
      out.insert(out.end(), {p.x(), p.y(), p.z()});
    }
  }
  return out;
}

TEST(DepthImage, RlbenchDecodingMatchesTheReleaseBitForBit) {
  Result<cv::Mat> d = load_depth(fixture("depth_rlbench_24x16.png"), DepthEncoding::kRlbench);
  ASSERT_TRUE(d.is_ok()) << d.status().message();
  Result<NpyArray> want = read_npy(fixture("depth_rlbench_24x16_m.npy"));
  ASSERT_TRUE(want.is_ok()) << want.status().message();
  ASSERT_EQ(want.value().dtype, NpyDtype::kF64);
  ASSERT_EQ(want.value().shape, (std::vector<int64_t>{16, 24}));
  const double* w = want.value().f64();
  for (int v = 0; v < 16; ++v) {
    for (int u = 0; u < 24; ++u) {
      ASSERT_EQ(d.value().at<double>(v, u), w[v * 24 + u]) << "pixel (" << u << ", " << v << ")";
    }
  }
  // The extreme codes land on the near and far planes.
  EXPECT_EQ(d.value().at<double>(0, 0), kRlbenchNear);
  EXPECT_NEAR(d.value().at<double>(0, 3), kRlbenchFar, 1e-15);
}

TEST(DepthImage, BackProjectionMatchesTheReleaseBitForBit) {
  Result<cv::Mat> d = load_depth(fixture("depth_rlbench_24x16.png"), DepthEncoding::kRlbench);
  ASSERT_TRUE(d.is_ok());
  Result<NpyArray> want = read_npy(fixture("points_rlbench_24x16.npy"));
  ASSERT_TRUE(want.is_ok());
  const std::vector<double> got = backproject_all(d.value(), Intrinsics{-351.6771208, -351.6771208, 128.0, 128.0});
  ASSERT_EQ(static_cast<int64_t>(got.size()), want.value().num_elements());
  for (size_t i = 0; i < got.size(); ++i) ASSERT_EQ(got[i], want.value().f64()[i]) << "element " << i;
}

TEST(DepthImage, SharedRlbenchDepthsMatchTheReleaseBitForBit) {
  const std::string dir = testing::rlbench_dir();
  if (dir.empty()) GTEST_SKIP() << "shared RLBench data not found (set I2A_SHARED_DIR to the shared folder)";
  std::string json;
  if (!read_file_bytes(fixture("release_depth_hashes.json"), 1 << 20, &json).is_ok()) {
    GTEST_SKIP() << "fixtures/goal/release_depth_hashes.json missing: run tests/goal/make_fixtures.py";
  }
  int checked = 0;
  for (const testing::RlbenchTask& t : testing::rlbench_tasks()) {
    const std::string name = std::string(t.depth) + ".png";
    const size_t at = json.find("\"" + name + "\"");
    ASSERT_NE(at, std::string::npos) << name;
    const auto field = [&](const std::string& key) {
      const size_t k = json.find("\"" + key + "\": \"", at);
      return json.substr(k + key.size() + 5, 16);
    };
    Result<cv::Mat> d = load_depth(dir + "/image/depth/" + name, DepthEncoding::kRlbench);
    ASSERT_TRUE(d.is_ok()) << d.status().message();
    ASSERT_TRUE(d.value().isContinuous());
    char hex[17];
    std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(XXH64(d.value().data, d.value().total() * sizeof(double), 0)));
    EXPECT_EQ(hex, field("depth_f64_xxh64")) << name;
    const std::vector<double> pts = backproject_all(d.value(), rlbench_front_intrinsics(d.value().cols));
    std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(XXH64(pts.data(), pts.size() * sizeof(double), 0)));
    EXPECT_EQ(hex, field("points_f64_xxh64")) << name;
    ++checked;
  }
  EXPECT_EQ(checked, 7);
}

TEST(DepthImage, Mm16AndM32) {
  cv::Mat mm(2, 3, CV_16UC1);
  mm.at<uint16_t>(0, 0) = 0;
  mm.at<uint16_t>(0, 1) = 1234;
  mm.at<uint16_t>(1, 2) = 65535;
  Result<cv::Mat> d = decode_depth(mm, DepthEncoding::kMm16, "mm");
  ASSERT_TRUE(d.is_ok());
  EXPECT_EQ(d.value().at<double>(0, 0), 0.0);
  EXPECT_DOUBLE_EQ(d.value().at<double>(0, 1), 1.234);
  cv::Mat m32(2, 2, CV_32FC1, cv::Scalar(1.5f));
  d = decode_depth(m32, DepthEncoding::kM32, "m32");
  ASSERT_TRUE(d.is_ok());
  EXPECT_EQ(d.value().at<double>(1, 1), 1.5);
}

TEST(DepthImage, NamedErrors) {
  cv::Mat rgb8(2, 2, CV_8UC3, cv::Scalar(0, 0, 0));
  cv::Mat gray16(2, 2, CV_16UC1, cv::Scalar(0));
  Result<cv::Mat> r = decode_depth(gray16, DepthEncoding::kRlbench, "d.png");
  ASSERT_FALSE(r.is_ok());
  EXPECT_NE(r.status().message().find("expected an 8-bit 3-channel"), std::string::npos) << r.status().message();
  r = decode_depth(rgb8, DepthEncoding::kMm16, "d.png");
  ASSERT_FALSE(r.is_ok());
  EXPECT_NE(r.status().message().find("16-bit single-channel"), std::string::npos);
  cv::Mat nan(2, 2, CV_32FC1, cv::Scalar(1.0f));
  nan.at<float>(1, 0) = std::numeric_limits<float>::quiet_NaN();
  r = decode_depth(nan, DepthEncoding::kM32, "d.npy");
  ASSERT_FALSE(r.is_ok());
  EXPECT_NE(r.status().message().find("non-finite value at pixel (u=0, v=1)"), std::string::npos) << r.status().message();
  cv::Mat neg(1, 1, CV_32FC1, cv::Scalar(-1.0f));
  EXPECT_FALSE(decode_depth(neg, DepthEncoding::kM32, "d.npy").is_ok());
  EXPECT_FALSE(parse_depth_encoding("meters").is_ok());
  EXPECT_FALSE(load_depth("/nonexistent.png", DepthEncoding::kRlbench).is_ok());
}

TEST(DepthImage, EncodeDecodeRoundTripWithinOneCode) {
  cv::Mat z(3, 3, CV_64FC1);
  for (int i = 0; i < 9; ++i) z.at<double>(i / 3, i % 3) = 0.01 + 0.5 * i;
  Result<cv::Mat> back = decode_depth(encode_rlbench_depth(z), DepthEncoding::kRlbench, "rt");
  ASSERT_TRUE(back.is_ok());
  const double quantum = (kRlbenchFar - kRlbenchNear) / 16777215.0;
  for (int i = 0; i < 9; ++i) EXPECT_NEAR(back.value().at<double>(i / 3, i % 3), std::min(z.at<double>(i / 3, i % 3), kRlbenchFar), quantum);
}

}  // namespace
}  // namespace i2a::goal
