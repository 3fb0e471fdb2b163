// 4x4 text matrices: numpy.savetxt layout, round trip, and the rigidity
// check with a named reason for each violation.
#include <gtest/gtest.h>

#include <string>

#include "goal/matrix_text.h"
#include "goal/rigid_transform.h"

namespace i2a::goal {
namespace {

TEST(MatrixText, ParsesSavetxtLayoutWithCommentsAndCommas) {
  const std::string text = "# pose\n1.0 0 0 0.5\n0,1,0,-0.25\n\n0 0 1 1e-3\n0 0 0 1\n";
  Result<Eigen::Matrix4d> m = parse_matrix4_text(text, "p.txt");
  ASSERT_TRUE(m.is_ok()) << m.status().message();
  EXPECT_DOUBLE_EQ(m.value()(0, 3), 0.5);
  EXPECT_DOUBLE_EQ(m.value()(1, 3), -0.25);
  EXPECT_DOUBLE_EQ(m.value()(2, 3), 1e-3);
  EXPECT_TRUE(check_rigid(m.value(), "p.txt").is_ok());
}

TEST(MatrixText, FormatRoundTripsExactly) {
  RigidTransform t{axis_angle(Eigen::Vector3d(1, 2, 3), 0.7), Eigen::Vector3d(0.1, -1.0 / 3.0, 2.0)};
  Result<Eigen::Matrix4d> m = parse_matrix4_text(format_matrix4(t.matrix()), "rt");
  ASSERT_TRUE(m.is_ok());
  EXPECT_EQ(m.value(), t.matrix());
}

TEST(MatrixText, ShapeErrors) {
  const std::pair<const char*, const char*> cases[] = {
      {"1 0 0 0\n0 1 0 0\n0 0 1 0\n", "got 3 rows"},
      {"1 0 0 0 0\n", "more than 4 numbers"},
      {"1 0 0\n", "expected 4 numbers, got 3"},
      {"1 0 0 x\n", "not a number"},
      {"1 0 0 nan\n0 1 0 0\n0 0 1 0\n0 0 0 1\n", "non-finite"},
      {"1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n1 1 1 1\n", "more than 4 rows"},
  };
  for (const auto& [text, expect] : cases) {
    Result<Eigen::Matrix4d> m = parse_matrix4_text(text, "m.txt");
    ASSERT_FALSE(m.is_ok()) << text;
    EXPECT_NE(m.status().message().find(expect), std::string::npos) << m.status().message();
  }
}

TEST(MatrixText, NonRigidPosesAreRejectedWithTheReason) {
  Eigen::Matrix4d scaled = Eigen::Matrix4d::Identity();
  scaled.topLeftCorner<3, 3>() *= 1.5;
  Status s = check_rigid(scaled, "pose.txt");
  ASSERT_FALSE(s.is_ok());
  EXPECT_NE(s.message().find("not orthonormal"), std::string::npos) << s.message();

  Eigen::Matrix4d mirror = Eigen::Matrix4d::Identity();
  mirror(0, 0) = -1.0;
  s = check_rigid(mirror, "pose.txt");
  ASSERT_FALSE(s.is_ok());
  EXPECT_NE(s.message().find("determinant -1"), std::string::npos) << s.message();

  Eigen::Matrix4d row = Eigen::Matrix4d::Identity();
  row(3, 0) = 0.5;
  s = check_rigid(row, "pose.txt");
  ASSERT_FALSE(s.is_ok());
  EXPECT_NE(s.message().find("last row"), std::string::npos);
}

TEST(MatrixText, ReleaseExtrinsicIsRigidAtSavetxtPrecision) {
  // The release's extrinsic has 9 significant digits; it must pass.
  const std::string text =
      "1.19209290e-07 -4.22617942e-01 -9.06307936e-01  1.34999919e+00\n"
      "-1.00000000e+00 -5.96046448e-07  1.49011612e-07  3.71546562e-08\n"
      "-5.66244125e-07  9.06307936e-01 -4.22617912e-01  1.57999933e+00\n"
      "0.00000000e+00  0.00000000e+00  0.00000000e+00  1.00000000e+00\n";
  Result<Eigen::Matrix4d> m = parse_matrix4_text(text, "extrinsic.txt");
  ASSERT_TRUE(m.is_ok());
  EXPECT_TRUE(check_rigid(m.value(), "extrinsic.txt").is_ok());
}

}  // namespace
}  // namespace i2a::goal
