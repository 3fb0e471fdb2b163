// Camera conventions: the README's RLBench intrinsics, numpy-style rounding
// in projection, and back-projection / projection consistency.
#include <gtest/gtest.h>

#include "goal/camera.h"

namespace i2a::goal {
namespace {

TEST(Camera, RlbenchFrontIntrinsicsMatchTheReadme) {
  const Intrinsics k256 = rlbench_front_intrinsics(256), k1024 = rlbench_front_intrinsics(1024);
  // README / release: fx = fy = -351.6771208 at 256, cx = cy = 128. The
  // release's constant is 3e-8 (relative) off -(W/2)/tan(20 deg); the
  // formula is used here for every width.
  EXPECT_NEAR(k256.fx, -351.6771208, 2e-5);
  EXPECT_EQ(k256.fx, k256.fy);
  EXPECT_EQ(k256.cx, 128.0);
  EXPECT_NEAR(k1024.fx, -1406.7084832, 1e-4);
  EXPECT_NEAR(k1024.fx, 4.0 * k256.fx, 1e-9);
  EXPECT_EQ(k1024.cx, 512.0);
  // The same camera at another size scales exactly (W/2 and f ~ W).
  EXPECT_EQ(k256.scaled(4.0).cx, k1024.cx);
}

TEST(Camera, ParseIntrinsics) {
  Result<Intrinsics> k = parse_intrinsics("-351.6771208,-351.6771208,128,128");
  ASSERT_TRUE(k.is_ok());
  EXPECT_DOUBLE_EQ(k.value().fx, -351.6771208);
  for (const char* bad : {"1,2,3", "1,2,3,4,5", "0,1,2,3", "a,b,c,d", "1,2,3,nan", "1,,2,3"}) {
    EXPECT_FALSE(parse_intrinsics(bad).is_ok()) << bad;
  }
}

TEST(Camera, ProjectionRoundsHalfToEvenLikeNumpy) {
  const Intrinsics k{100.0, 100.0, 0.0, 0.0};
  // u = x fx / z + cx = 2.5 -> 2 (even), 3.5 -> 4, -0.5 -> out of image.
  EXPECT_EQ(k.project({0.025, 0.0, 1.0}, 10, 10)->x(), 2);
  EXPECT_EQ(k.project({0.035, 0.0, 1.0}, 10, 10)->x(), 4);
  EXPECT_FALSE(k.project({0.0, 0.0, -1.0}, 10, 10).has_value());
  EXPECT_FALSE(k.project({0.2, 0.0, 1.0}, 10, 10).has_value());
}

TEST(Camera, BackprojectThenProjectReturnsThePixel) {
  const Intrinsics k = rlbench_front_intrinsics(256);
  for (int v = 0; v < 256; v += 17) {
    for (int u = 0; u < 256; u += 13) {
      const auto px = k.project(k.backproject(u, v, 1.2345), 256, 256);
      ASSERT_TRUE(px.has_value());
      EXPECT_EQ(px->x(), u);
      EXPECT_EQ(px->y(), v);
    }
  }
}

}  // namespace
}  // namespace i2a::goal
