// Farthest point sampling: the golden features give exactly the golden
// indices, and the tie rules (lowest index, NaN never picked, all-zero -> 0).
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

}  // namespace
}  // namespace i2a::runtime
