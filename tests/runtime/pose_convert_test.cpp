// Interface pose conversions against the golden run (bit for bit where the
// reference's float32 order is reproduced) and against their definitions.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

#include "runtime/pose_convert.h"
#include "tests/runtime/runtime_test_support.h"

namespace i2a::runtime {
namespace {

using testing::golden_dir;
using testing::load_golden;

WorkspaceBounds golden_bounds() {
  const NpyArray b = load_golden("gripper_loc_bounds");
  return make_bounds({b.f64()[0], b.f64()[1], b.f64()[2]}, {b.f64()[3], b.f64()[4], b.f64()[5]});
}

TEST(PoseConvert, GripperHistoryMatchesTheReferenceBitForBit) {
  if (golden_dir().empty()) GTEST_SKIP() << "shared golden data is absent";
  const NpyArray in = load_golden("curr_gripper");              // (1, 3, 8)
  const NpyArray want = load_golden("curr_gripper_internal");  // (1, 3, 9)
  const WorkspaceBounds b = golden_bounds();
  for (int i = 0; i < 3; ++i) {
    float out[9];
    gripper_to_internal(in.f32() + i * 8, b, /*xyzw=*/true, out);
    EXPECT_EQ(std::memcmp(out, want.f32() + i * 9, sizeof(out)), 0) << "history " << i;
  }
}

TEST(PoseConvert, OutputConversionMatchesTheReference) {
  if (golden_dir().empty()) GTEST_SKIP() << "shared golden data is absent";
  const NpyArray fin = load_golden("trajectory_final_internal");  // (1, 2, 10)
  const NpyArray want = load_golden("output_trajectory");         // (1, 2, 8)
  const WorkspaceBounds b = golden_bounds();
  double max_err = 0;
  for (int r = 0; r < 2; ++r) {
    float out[8];
    internal_to_pose(fin.f32() + r * 10, b, true, out);
    out[7] = sigmoid(fin.f32()[r * 10 + 9]);
    for (int i = 0; i < 8; ++i) max_err = std::max(max_err, std::abs(static_cast<double>(out[i] - want.f32()[r * 8 + i])));
  }
  std::printf("output conversion: max |ours - reference| = %.3g\n", max_err);
  EXPECT_LE(max_err, 2.5e-7);  // float32 ulp level (sqrt/exp rounding differences)
}

TEST(PoseConvert, QuaternionRoundTripsThroughSixD) {
  std::mt19937 rng(3);
  std::normal_distribution<float> n(0.0f, 1.0f);
  const WorkspaceBounds b = make_bounds({-1, -1, -1}, {1, 1, 1});
  for (int i = 0; i < 1000; ++i) {
    float q[4] = {n(rng), n(rng), n(rng), n(rng)};
    const float norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    float in[7] = {0.1f, -0.2f, 0.3f, q[0] / norm, q[1] / norm, q[2] / norm, q[3] / norm};
    float internal[9], back[7];
    gripper_to_internal(in, b, true, internal);
    internal_to_pose(internal, b, true, back);
    // Same rotation up to sign.
    double dot = 0;
    for (int k = 0; k < 4; ++k) dot += static_cast<double>(in[3 + k] * back[3 + k]);
    ASSERT_NEAR(std::abs(dot), 1.0, 1e-5) << "sample " << i;
    for (int a = 0; a < 3; ++a) ASSERT_NEAR(back[a], in[a], 1e-6);
  }
}

TEST(PoseConvert, WorkspaceNormalisationMapsBoundsToMinusOneOne) {
  const WorkspaceBounds b = make_bounds({-0.5, 0.0, 1.0}, {0.5, 2.0, 1.5});
  EXPECT_EQ(normalise_coordinate(-0.5f, b, 0), -1.0f);
  EXPECT_EQ(normalise_coordinate(0.5f, b, 0), 1.0f);
  EXPECT_EQ(normalise_coordinate(1.0f, b, 1), 0.0f);
  EXPECT_EQ(unnormalise_coordinate(-1.0f, b, 2), 1.0f);
  EXPECT_EQ(unnormalise_coordinate(1.0f, b, 2), 1.5f);
}

}  // namespace
}  // namespace i2a::runtime
