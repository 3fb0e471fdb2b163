// Farthest point sampling: the golden features give exactly the golden
// indices, and the tie rules (lowest index, NaN never picked, all-zero -> 0);
// decision margins, and a near-tie built on purpose that a 1e-6 relative
// feature change flips (the case --decisions replay exists for).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "runtime/farthest_point_sampling.h"
#include "tests/runtime/runtime_test_support.h"

namespace i2a::runtime {
namespace {

using testing::golden_dir;
using testing::load_golden;

TEST(Fps, GoldenFeaturesGiveTheGoldenIndices) {
  if (golden_dir().empty()) GTEST_SKIP() << "shared golden data is absent";
  const NpyArray feats = load_golden("context_feats");  // (1, 2048, 120)
  const NpyArray want = load_golden("fps_indices");     // (1, 409)
  std::vector<double> dist(2048);
  std::vector<int64_t> idx(409);
  farthest_point_sample(feats.f32(), 2048, 120, 409, dist.data(), idx.data());
  for (int i = 0; i < 409; ++i) ASSERT_EQ(idx[static_cast<size_t>(i)], want.i64()[i]) << "pick " << i;
}

TEST(Fps, TiesPickTheLowestIndex) {
  // Points on a line: 0, 1, 2, 3 with 1 and 3 at equal distance from 2.
  const float f[5] = {0.0f, 4.0f, 2.0f, 4.0f, -4.0f};
  std::vector<double> dist(5);
  int64_t idx[3];
  farthest_point_sample(f, 5, 1, 3, dist.data(), idx);
  EXPECT_EQ(idx[0], 0);
  EXPECT_EQ(idx[1], 1);  // 4 at index 1 and 3 tie with -4: |4|, |4|, |-4| -> lowest index 1
  EXPECT_EQ(idx[2], 4);  // distances to {0, 4}: 3 -> 0, 4 -> 16, 2 -> 4
}

TEST(Fps, NanIsNeverPickedAndAllZeroGivesZero) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float f[4] = {0.0f, nan, 1.0f, 0.5f};
  std::vector<double> dist(4);
  int64_t idx[3];
  farthest_point_sample(f, 4, 1, 3, dist.data(), idx);
  EXPECT_EQ(idx[1], 2);
  EXPECT_EQ(idx[2], 3);
  const float zeros[6] = {};
  int64_t z[3];
  farthest_point_sample(zeros, 3, 2, 3, dist.data(), z);
  EXPECT_EQ(z[0], 0);
  EXPECT_EQ(z[1], 0);
  EXPECT_EQ(z[2], 0);
}

TEST(Fps, MarginsGiveTheSamePicksAndTheGapToTheRunnerUp) {
  // 1-D points: distances from 0 are 100, 81, 64, 1 -> pick 1 has margin (100 - 81) / 100.
  const float f[5] = {0.0f, 10.0f, 9.0f, 8.0f, 1.0f};
  std::vector<double> dist(5), margins(3);
  int64_t a[3], b[3];
  farthest_point_sample(f, 5, 1, 3, dist.data(), a);
  farthest_point_sample_margins(f, 5, 1, 3, dist.data(), b, margins.data());
  for (int i = 0; i < 3; ++i) EXPECT_EQ(a[i], b[i]);
  EXPECT_DOUBLE_EQ(margins[1], 0.19);
  // Pick 2: distances to {0, 10}: 9 -> 1, 8 -> 4, 1 -> 1 (min(1, 81)) -> 8 with margin (4 - 1) / 4.
  EXPECT_EQ(b[2], 3);
  EXPECT_DOUBLE_EQ(margins[2], 0.75);
}

TEST(Fps, NearTieFlipsUnderARelativeChangeOfOneMillionthAndItsMarginSaysSo) {
  // Two candidates at distance 1 and 1 + 2e-7 (relative) from the start
  // point: the pick follows the 2e-7 gap. Moving the nearer one out by 1e-6
  // relative (the size of float32 differences between two correct
  // implementations) flips the pick; the margin of the reference pick is
  // far below 1e-5, so the flip is expected, not an error.
  const int64_t dim = 4;
  std::vector<float> f = {0, 0, 0, 0,  //
                          1.0f, 0, 0, 0,  //
                          0, 1.0000001f, 0, 0,  //
                          0.1f, 0.1f, 0, 0};
  std::vector<double> dist(4), margins(2);
  int64_t ref[2], moved[2];
  farthest_point_sample_margins(f.data(), 4, dim, 2, dist.data(), ref, margins.data());
  EXPECT_EQ(ref[1], 2);
  EXPECT_LT(margins[1], 1e-5);
  EXPECT_GT(margins[1], 0.0);
  f[4] = 1.000001f;  // candidate 1 moves out by 1e-6 relative
  farthest_point_sample(f.data(), 4, dim, 2, dist.data(), moved);
  EXPECT_EQ(moved[1], 1) << "the near-tie did not flip";
}

}  // namespace
}  // namespace i2a::runtime
