// Chunk, joint-state and cloud parsing for `i2a check`.
#include "safety/chunk_io.h"

#include <cmath>
#include <cstring>

#include <gtest/gtest.h>

namespace i2a::safety {
namespace {

NpyArray f32_array(std::vector<int64_t> shape, const std::vector<float>& values) {
  NpyArray a;
  a.dtype = NpyDtype::kF32;
  a.shape = std::move(shape);
  a.data.resize(values.size() * 4);
  if (!values.empty()) std::memcpy(a.data.data(), values.data(), a.data.size());
  return a;
}

TEST(ChunkIo, ReadsBothShapesAndQuaternionOrders) {
  const std::vector<float> v = {0.1f, 0.2f, 0.3f, 1, 0, 0, 0, 1, 0.4f, 0.5f, 0.6f, 0, 0, 0, 1, 0};
  const Result<std::vector<ChunkPose>> a = chunk_from_npy(f32_array({1, 2, 8}, v), QuaternionLayout::kXyzw, "c");
  ASSERT_TRUE(a.is_ok()) << a.status().message();
  ASSERT_EQ(a->size(), 2u);
  EXPECT_FLOAT_EQ(static_cast<float>(a.value()[1].position.z()), 0.6f);
  EXPECT_EQ(a.value()[0].quaternion_xyzw, Eigen::Vector4d(1, 0, 0, 0));
  EXPECT_EQ(a.value()[1].openness, 0.0);
  const Result<std::vector<ChunkPose>> b = chunk_from_npy(f32_array({2, 8}, v), QuaternionLayout::kWxyz, "c");
  ASSERT_TRUE(b.is_ok());
  // wxyz (1, 0, 0, 0) is the identity: xyzw (0, 0, 0, 1).
  EXPECT_EQ(b.value()[0].quaternion_xyzw, Eigen::Vector4d(0, 0, 0, 1));
}

TEST(ChunkIo, WrongShapesAndTypesAreNamed) {
  const std::vector<float> v(14, 0.0f);
  const Result<std::vector<ChunkPose>> a = chunk_from_npy(f32_array({2, 7}, v), QuaternionLayout::kXyzw, "x.npy");
  ASSERT_FALSE(a.is_ok());
  EXPECT_NE(a.status().message().find("x.npy"), std::string::npos);
  EXPECT_NE(a.status().message().find("(2, 7)"), std::string::npos) << a.status().message();
  EXPECT_FALSE(chunk_from_npy(f32_array({2, 1, 8}, std::vector<float>(16)), QuaternionLayout::kXyzw, "c").is_ok());
  EXPECT_FALSE(chunk_from_npy(f32_array({0, 8}, {}), QuaternionLayout::kXyzw, "c").is_ok());
  NpyArray ints = f32_array({1, 8}, std::vector<float>(8));
  ints.dtype = NpyDtype::kI32;
  EXPECT_FALSE(chunk_from_npy(ints, QuaternionLayout::kXyzw, "c").is_ok());
}

TEST(ChunkIo, JointText) {
  const Result<robot::JointVector> q = parse_joint_text("# q0\n0 -0.785, 0 -2.356\n0 1.571 0.785\n", "q.txt");
  ASSERT_TRUE(q.is_ok()) << q.status().message();
  EXPECT_DOUBLE_EQ(q.value()[6], 0.785);
  EXPECT_TRUE(std::isnan(parse_joint_text("nan 0 0 0 0 0 0", "q").value()[0]));
  const Result<robot::JointVector> short_q = parse_joint_text("1 2 3", "q.txt");
  ASSERT_FALSE(short_q.is_ok());
  EXPECT_NE(short_q.status().message().find("got 3"), std::string::npos);
  EXPECT_FALSE(parse_joint_text("1 2 3 4 5 6 7 8", "q").is_ok());
  EXPECT_FALSE(parse_joint_text("1 2 3 4 5 6 x", "q").is_ok());
}

TEST(ChunkIo, CloudShapes) {
  EXPECT_EQ(cloud_from_npy(f32_array({2, 3}, {1, 2, 3, 4, 5, 6}), "c").value().size(), 2u);
  EXPECT_EQ(cloud_from_npy(f32_array({1, 2, 3}, {1, 2, 3, 4, 5, 6}), "c").value()[1].z(), 6.0);
  EXPECT_FALSE(cloud_from_npy(f32_array({3, 2}, {1, 2, 3, 4, 5, 6}), "c").is_ok());
}

}  // namespace
}  // namespace i2a::safety
