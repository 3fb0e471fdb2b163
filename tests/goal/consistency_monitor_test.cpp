// The object-action consistency monitor: zero error when the gripper moves
// the object exactly as T_obj says, the release's sigmoid penalties, the
// tolerance flags, and why the centroid convention is needed.
#include <gtest/gtest.h>

#include <cmath>

#include "goal/consistency_monitor.h"

namespace i2a::goal {
namespace {

// A T_obj (centroid convention about c) and the grasp and release poses of a
// gripper that carries the object through exactly that motion.
struct Scene {
  Eigen::Vector3d c{0.3, -0.1, 0.85};
  RigidTransform t_obj{axis_angle(Eigen::Vector3d(0, 0, 1), 0.8), Eigen::Vector3d(-0.1, 0.2, 0.05)};
  RigidTransform grasp{axis_angle(Eigen::Vector3d(1, 0, 0), M_PI), Eigen::Vector3d(0.32, -0.1, 0.95)};
  RigidTransform release() const {
    const RigidTransform motion = to_origin_convention(t_obj, c);  // world-frame motion of the object
    return motion * grasp;                                         // the gripper rides along
  }
};

TEST(ConsistencyMonitor, AgreeingMotionHasZeroErrorAndTheReleasePenaltyFloor) {
  const Scene s;
  const ConsistencyMonitor m(s.t_obj, s.c);
  const ChunkConsistency c = m.check(3, s.grasp, s.release());
  EXPECT_LT(c.theta, 1e-7);
  EXPECT_LT(c.distance, 1e-12);
  // sigmoid(10 * (0 - 0.1)) and sigmoid(10 * (0 - 0.01)), the release's values at zero error.
  EXPECT_NEAR(c.rotation_penalty, 1.0 / (1.0 + std::exp(1.0)), 1e-7);
  EXPECT_NEAR(c.translation_penalty, 1.0 / (1.0 + std::exp(0.1)), 1e-12);
  EXPECT_FALSE(c.exceeds_rotation);
  EXPECT_FALSE(c.disagrees);
}

TEST(ConsistencyMonitor, FlagsOnlyWhenBothTolerancesAreExceeded) {
  const Scene s;
  const ConsistencyMonitor m(s.t_obj, s.c);
  // An extra 0.2 rad about the object's goal centroid: the rotation is off,
  // the centroid is where it should be, so only one tolerance is exceeded.
  const RigidTransform turn = to_origin_convention({axis_angle(Eigen::Vector3d(0, 0, 1), 0.2), Eigen::Vector3d::Zero()}, s.c + s.t_obj.t);
  ChunkConsistency c = m.check(0, s.grasp, turn * s.release());
  EXPECT_NEAR(c.theta, 0.2, 1e-9);
  EXPECT_TRUE(c.exceeds_rotation);
  EXPECT_LT(c.distance, 1e-12);  // the centroid itself did not move: only rotation exceeded
  EXPECT_FALSE(c.disagrees);
  // A 5 cm shift and a 0.3 rad turn: both exceeded.
  const RigidTransform off{axis_angle(Eigen::Vector3d(1, 0, 0), 0.3), Eigen::Vector3d(0.05, 0, 0)};
  c = m.check(1, s.grasp, off * s.release());
  EXPECT_TRUE(c.exceeds_rotation);
  EXPECT_TRUE(c.exceeds_translation);
  EXPECT_TRUE(c.disagrees);
  EXPECT_GT(c.translation_penalty, 0.5);
}

TEST(ConsistencyMonitor, TheReleaseOriginConventionMisjudgesAgreeingMotion) {
  // The release compares t = p_e - R p_s with T_obj's centroid displacement.
  // For a motion that agrees exactly, that comparison is off by (R - I) c.
  const Scene s;
  const RigidTransform t_act = s.release() * s.grasp.inverse();
  const double release_distance = (t_act.t - s.t_obj.t).norm();
  const double expected = ((t_act.R - Eigen::Matrix3d::Identity()) * s.c).norm();
  EXPECT_NEAR(release_distance, expected, 1e-12);
  EXPECT_GT(release_distance, 0.1);  // ten times the 1 cm tolerance
  EXPECT_LT(ConsistencyMonitor(s.t_obj, s.c).check(0, s.grasp, s.release()).distance, 1e-12);
}

TEST(ConsistencyMonitor, ChunksAfterTheGraspAreChecked) {
  const Scene s;
  const ConsistencyMonitor m(s.t_obj, s.c);
  std::vector<std::vector<GripperWaypoint>> chunks(4);
  const RigidTransform approach{s.grasp.R, s.grasp.t + Eigen::Vector3d(0, 0, 0.1)};
  chunks[0] = {{approach, 1.0}, {s.grasp, 1.0}};
  chunks[1] = {{s.grasp, 0.0}, {s.grasp, 0.0}};                      // closes: the grasp
  chunks[2] = {{RigidTransform{s.grasp.R, s.grasp.t + Eigen::Vector3d(0, 0, 0.2)}, 0.0}};  // in transit
  chunks[3] = {{s.release(), 0.0}};
  const ConsistencyReport rep = monitor_chunks(m, chunks);
  EXPECT_EQ(rep.grasp_chunk, 1);
  ASSERT_EQ(rep.chunks.size(), 2u);
  EXPECT_EQ(rep.chunks[0].chunk, 2);
  EXPECT_TRUE(rep.chunks[0].exceeds_rotation);  // mid-transport: the turn is not done yet
  EXPECT_FALSE(rep.chunks[1].disagrees);
  EXPECT_LT(rep.chunks[1].distance, 1e-12);
  const std::string json = rep.to_json();
  EXPECT_NE(json.find("\"grasp_chunk\":1"), std::string::npos) << json;
  EXPECT_NE(json.find("\"disagrees\":false"), std::string::npos);
  // No grasp at all: nothing to check.
  std::vector<std::vector<GripperWaypoint>> open(2, std::vector<GripperWaypoint>{{s.grasp, 1.0}});
  EXPECT_EQ(monitor_chunks(m, open).grasp_chunk, -1);
  EXPECT_TRUE(monitor_chunks(m, open).chunks.empty());
}

TEST(ConsistencyMonitor, UsesTheVerdictOnTObjAndItsAlternatives) {
  // T_obj ambiguous (a cup: the same goal turned 90 deg about the vertical
  // axis through its centroid fits as well); the policy carries the cup to
  // the alternative. It disagrees with T_obj, agrees with the alternative,
  // and the report says T_obj was not confident.
  const Scene s;
  const RigidTransform alt{axis_angle(Eigen::Vector3d(0, 0, 1), 0.8 + M_PI / 2), s.t_obj.t};
  ConsistencyMonitor m(s.t_obj, s.c);
  m.set_reference(RegistrationVerdict::kAmbiguous, {"ambiguous: a pose 90.0 deg away scores 0.98 of the best"}, {alt});
  const RigidTransform release_alt = to_origin_convention(alt, s.c) * s.grasp;
  const ChunkConsistency c = m.check(2, s.grasp, release_alt);
  EXPECT_TRUE(c.exceeds_rotation);
  EXPECT_EQ(c.matches_alternative, 0);
  EXPECT_EQ(m.check(2, s.grasp, s.release()).matches_alternative, -1);  // agrees with T_obj itself
  std::vector<std::vector<GripperWaypoint>> chunks{{{s.grasp, 1.0}, {s.grasp, 0.0}}, {{release_alt, 0.0}}};
  const std::string json = monitor_chunks(m, chunks).to_json();
  EXPECT_NE(json.find("\"t_obj_verdict\":\"ambiguous\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"matches_alternative\":0"), std::string::npos) << json;
  // A confident T_obj has no alternatives to agree with.
  m.set_reference(RegistrationVerdict::kConfident, {}, {alt});
  EXPECT_EQ(m.check(2, s.grasp, release_alt).matches_alternative, -1);
}

}  // namespace
}  // namespace i2a::goal
