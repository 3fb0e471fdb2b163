// Kabsch with known correspondences, and the release's random-pair variant:
// exact on corresponding sets, wrong as soon as the pairing is by chance.
#include <gtest/gtest.h>

#include <cmath>

#include "goal/kabsch.h"
#include "goal/random.h"

namespace i2a::goal {
namespace {

std::vector<Eigen::Vector3d> random_points(uint64_t seed, size_t n) {
  SplitMix64 rng(seed);
  std::vector<Eigen::Vector3d> p(n);
  for (auto& q : p) q = Eigen::Vector3d(rng.uniform() - 0.5, 0.5 * (rng.uniform() - 0.5), 0.2 * (rng.uniform() - 0.5));
  return p;
}

TEST(Kabsch, RecoversAKnownMotionExactly) {
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    SplitMix64 rng(seed * 77);
    const RigidTransform truth{axis_angle(Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()), 3.0 * rng.uniform()),
                               Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal())};
    const std::vector<Eigen::Vector3d> src = random_points(seed, 50);
    std::vector<Eigen::Vector3d> dst;
    for (const auto& p : src) dst.push_back(truth.apply(p));
    Result<RigidTransform> r = kabsch(src, dst);
    ASSERT_TRUE(r.is_ok()) << r.status().message();
    EXPECT_LT((r.value().R - truth.R).norm(), 1e-12) << "seed " << seed;
    EXPECT_LT((r.value().t - truth.t).norm(), 1e-9) << "seed " << seed;
    EXPECT_NEAR(r.value().R.determinant(), 1.0, 1e-12);
  }
}

TEST(Kabsch, PlanarSetsGiveAProperRotationNotAReflection) {
  std::vector<Eigen::Vector3d> src, dst;
  for (int i = 0; i < 10; ++i) src.emplace_back(std::cos(i), std::sin(i), 0.0);
  const Eigen::Matrix3d r = axis_angle(Eigen::Vector3d::UnitX(), 0.5);
  for (const auto& p : src) dst.push_back(r * p);
  Result<RigidTransform> k = kabsch(src, dst);
  ASSERT_TRUE(k.is_ok());
  EXPECT_GT(k.value().R.determinant(), 0.0);
  EXPECT_LT((k.value().R - r).norm(), 1e-12);
}

TEST(Kabsch, DegenerateInputsAreErrors) {
  std::vector<Eigen::Vector3d> line;
  for (int i = 0; i < 5; ++i) line.emplace_back(i, 2.0 * i, 0.0);
  Result<RigidTransform> r = kabsch(line, line);
  ASSERT_FALSE(r.is_ok());
  EXPECT_NE(r.status().message().find("collinear"), std::string::npos);
  EXPECT_FALSE(kabsch(random_points(1, 2), random_points(2, 2)).is_ok());
  EXPECT_FALSE(kabsch(random_points(1, 5), random_points(2, 6)).is_ok());
  const std::vector<double> zero(5, 0.0);
  EXPECT_FALSE(kabsch(random_points(1, 5), random_points(2, 5), &zero).is_ok());
}

TEST(ReleaseRandomPairKabsch, ExactOnCorrespondingSetsWrongOnShuffledOnes) {
  const RigidTransform truth{axis_angle(Eigen::Vector3d(0.3, -1, 0.2), 0.9), Eigen::Vector3d(0.1, 0.2, -0.05)};
  const std::vector<Eigen::Vector3d> src = random_points(5, 400);
  std::vector<Eigen::Vector3d> dst;
  for (const auto& p : src) dst.push_back(truth.apply(p));
  // Same order, same size: the pairs happen to be right.
  Result<RigidTransform> same = release_random_pair_kabsch(src, dst, 1);
  ASSERT_TRUE(same.is_ok());
  EXPECT_LT((same.value().R - truth.R).norm(), 1e-12);
  // Any other order (two masks' pixels never correspond): the rotation is
  // arbitrary.
  std::vector<Eigen::Vector3d> shuffled = dst;
  SplitMix64 rng(9);
  for (size_t i = shuffled.size() - 1; i > 0; --i) std::swap(shuffled[i], shuffled[rng.below(i + 1)]);
  Result<RigidTransform> shuf = release_random_pair_kabsch(src, shuffled, 1);
  ASSERT_TRUE(shuf.is_ok());
  EXPECT_GT(rotation_angle_between(shuf.value().R, truth.R), 10.0 * M_PI / 180.0);
}

TEST(RigidTransform, CentroidConventionRoundTrip) {
  const RigidTransform origin{axis_angle(Eigen::Vector3d(1, 1, 0), 0.4), Eigen::Vector3d(0.3, 0, -0.1)};
  const Eigen::Vector3d c(0.5, -0.2, 0.8);
  const RigidTransform cen = to_centroid_convention(origin, c);
  // t_centroid is where the centroid goes, minus where it was.
  EXPECT_LT((cen.t - (origin.apply(c) - c)).norm(), 1e-15);
  const RigidTransform back = to_origin_convention(cen, c);
  EXPECT_LT((back.t - origin.t).norm(), 1e-15);
}

}  // namespace
}  // namespace i2a::goal
