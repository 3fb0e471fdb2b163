// The collision check: every verdict reason with the right body, the thin
// obstacle between two samples, grazing within the margin, free chunks.
#include "safety/chunk_check.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "safety/inverse_kinematics.h"
#include "tests/safety/safety_test_util.h"

namespace i2a::safety {
namespace {

using namespace i2a::safety::testing;
using robot::JointVector;

// The scene on the heap: the checker keeps a pointer to it.
struct Fixture {
  std::unique_ptr<Scene> scene;
  std::unique_ptr<ChunkChecker> checker_ptr;
  ChunkChecker& checker_ref() { return *checker_ptr; }
};

Fixture make(const std::vector<Eigen::Vector3d>& cloud, double margin = 0.01, SceneOptions so = test_scene_options(),
             const JointVector& q0 = robot::kReadyPose) {
  Result<Scene> scene = Scene::build(cloud, q0, 0.08, so);
  EXPECT_TRUE(scene.is_ok()) << scene.status().message();
  Fixture f;
  f.scene = std::make_unique<Scene>(std::move(scene.value()));
  CheckOptions co;
  co.margin = margin;
  Result<ChunkChecker> checker = ChunkChecker::create(*f.scene, co);
  EXPECT_TRUE(checker.is_ok());
  f.checker_ptr = std::make_unique<ChunkChecker>(std::move(checker.value()));
  return f;
}

// The joint state with the TCP at `p` (pointing down), from the ready pose.
JointVector state_at(const ChunkPose& p) {
  const Eigen::Vector4d& x = p.quaternion_xyzw;
  Eigen::Isometry3d target = Eigen::Isometry3d::Identity();
  target.linear() = Eigen::Quaterniond(x[3], x[0], x[1], x[2]).toRotationMatrix();
  target.translation() = p.position;
  const IkResult r = solve_ik(robot::RobotModel::kPanda, rlbench_default_base().inverse() * target, robot::kReadyPose);
  EXPECT_EQ(r.outcome, IkOutcome::kSolved);
  return r.q;
}

std::vector<Eigen::Vector3d> table_only() {
  std::vector<Eigen::Vector3d> c;
  add_table(&c);
  return c;
}

TEST(ChunkCheck, FreeSpaceChunkIsAcceptedAndPathEndsAtTheLastPose) {
  Fixture f = make(table_only());
  const std::vector<ChunkPose> chunk =
      line_chunk(down_pose(0.05, 0.0, 1.2), down_pose(0.35, 0.1, 0.95), 8);
  const CheckResult r = f.checker_ref().check(at_rest(robot::kReadyPose), 0.08, chunk);
  ASSERT_TRUE(r.verdict.accepted) << verdict_summary(r.verdict);
  EXPECT_GT(r.verdict.states_checked, 8);
  ASSERT_GT(r.path.waypoint_count(), 0);
  const JointVector end = r.path.position(r.path.length());
  EXPECT_LT((scene_tcp(end) - chunk.back().position).norm(), 1e-3);
  EXPECT_TRUE(std::isnan(r.verdict.t));
}

TEST(ChunkCheck, ThroughTheTableIsACollisionWithThePlane) {
  Fixture f = make(table_only());
  const std::vector<ChunkPose> chunk = line_chunk(down_pose(0.3, 0.0, 1.0), down_pose(0.35, 0.0, 0.70), 5);
  const CheckResult r = f.checker_ref().check(at_rest(robot::kReadyPose), 0.08, chunk);
  ASSERT_FALSE(r.verdict.accepted);
  EXPECT_EQ(r.verdict.reason, Reason::kCollision) << verdict_summary(r.verdict);
  EXPECT_EQ(r.verdict.obstacle_kind, ObstacleKind::kPlane);
  EXPECT_STREQ(r.verdict.obstacle, "table");
  const std::string body = r.verdict.body;
  // The hand's lower capsule reaches past the fingertips (franka_description).
  EXPECT_TRUE(body == "left_finger" || body == "right_finger" || body == "hand") << body;
  EXPECT_GE(r.verdict.chunk_index, 3);
  EXPECT_GT(r.verdict.s, 0.0);
  // The time along the timed path is reported and lies inside it.
  EXPECT_TRUE(std::isfinite(r.verdict.t));
  EXPECT_GT(r.verdict.t, 0.0);
  // The contact lies at the table.
  EXPECT_NEAR(r.verdict.where.z(), kTableZ, 0.02);
}

TEST(ChunkCheck, ThroughABoxIsACollisionWithScenePoints) {
  std::vector<Eigen::Vector3d> cloud = table_only();
  add_box(&cloud, Eigen::Vector3d(0.35, 0.0, 0.80), Eigen::Vector3d(0.1, 0.1, 0.1));
  Fixture f = make(cloud);
  std::vector<ChunkPose> chunk = line_chunk(down_pose(0.3, 0.0, 1.1), down_pose(0.35, 0.0, 1.0), 3);
  chunk.push_back(down_pose(0.35, 0.0, 0.82));
  const CheckResult r = f.checker_ref().check(at_rest(robot::kReadyPose), 0.08, chunk);
  ASSERT_FALSE(r.verdict.accepted);
  EXPECT_EQ(r.verdict.reason, Reason::kCollision) << verdict_summary(r.verdict);
  EXPECT_EQ(r.verdict.obstacle_kind, ObstacleKind::kPoint);
  const std::string body = r.verdict.body;
  // The hand's lower capsule reaches past the fingertips (franka_description).
  EXPECT_TRUE(body == "left_finger" || body == "right_finger" || body == "hand") << body;
  EXPECT_EQ(r.verdict.chunk_index, 3);
  // Contact at the box's top, within a voxel and the margin.
  EXPECT_NEAR(r.verdict.where.z(), 0.85, 0.02);
}

// A sheet of points 6 mm beside the hand's widest volume: inside a 10 mm
// margin (rejected), outside a 3 mm one (accepted).
TEST(ChunkCheck, GrazingWithinTheMarginIsRejectedOutsideItAccepted) {
  std::vector<Eigen::Vector3d> cloud = table_only();
  for (double x = 0.30; x <= 0.40; x += 0.002) {
    for (double z = 0.80; z <= 0.95; z += 0.002) cloud.push_back(Eigen::Vector3d(x, 0.096, z));
  }
  const ChunkPose above = down_pose(0.35, 0.0, 1.05);
  const JointVector start = state_at(above);
  const std::vector<ChunkPose> chunk = line_chunk(down_pose(0.35, 0.0, 1.0), down_pose(0.35, 0.0, 0.86), 4);
  {
    Fixture f = make(cloud, 0.01, test_scene_options(), start);
    const CheckResult r = f.checker_ref().check(at_rest(start), 0.08, chunk);
    ASSERT_FALSE(r.verdict.accepted);
    EXPECT_EQ(r.verdict.reason, Reason::kCollision) << verdict_summary(r.verdict);
    EXPECT_STREQ(r.verdict.body, "hand");
    EXPECT_EQ(r.verdict.obstacle_kind, ObstacleKind::kPoint);
  }
  {
    Fixture f = make(cloud, 0.003, test_scene_options(), start);
    const CheckResult r = f.checker_ref().check(at_rest(start), 0.08, chunk);
    EXPECT_TRUE(r.verdict.accepted) << verdict_summary(r.verdict);
  }
}

// A 4 mm sheet across the way between two poses 50 cm apart: both poses are
// free (a check at the waypoints alone passes), the path between is not.
TEST(ChunkCheck, ThinObstacleBetweenTwoSamplesIsCaught) {
  std::vector<Eigen::Vector3d> cloud = table_only();
  for (double x = 0.28; x <= 0.42; x += 0.002) {
    for (double z = 0.90; z <= 1.0; z += 0.002) {
      cloud.push_back(Eigen::Vector3d(x, 0.0, z));
      cloud.push_back(Eigen::Vector3d(x, 0.004, z));
    }
  }
  const ChunkPose a = down_pose(0.35, -0.25, 0.95), b = down_pose(0.35, 0.25, 0.95);
  const JointVector qa = state_at(a);
  Fixture f = make(cloud, 0.01, test_scene_options(), qa);
  // Each end alone is free.
  EXPECT_TRUE(f.checker_ref().check(at_rest(qa), 0.08, std::vector<ChunkPose>{a}).verdict.accepted);
  const CheckResult r = f.checker_ref().check(at_rest(qa), 0.08, std::vector<ChunkPose>{b});
  ASSERT_FALSE(r.verdict.accepted);
  EXPECT_EQ(r.verdict.reason, Reason::kCollision) << verdict_summary(r.verdict);
  EXPECT_EQ(r.verdict.chunk_index, 0);
  EXPECT_GT(r.verdict.s, 0.2 * r.path.length());
  EXPECT_LT(r.verdict.s, 0.8 * r.path.length());
  const JointVector qb = r.path.position(r.path.length());
  Fixture g = make(cloud, 0.01, test_scene_options(), qb);
  EXPECT_TRUE(g.checker_ref().check(at_rest(qb), 0.08, std::vector<ChunkPose>{b}).verdict.accepted);
  // The densification is what catches it: far more states than waypoints.
  EXPECT_GT(r.verdict.states_checked, 5);
}

TEST(ChunkCheck, UnreachablePoseIsReportedWithItsIndex) {
  Fixture f = make(table_only());
  const std::vector<ChunkPose> chunk = {down_pose(0.2, 0.0, 1.1), down_pose(1.3, 0.0, 0.9)};
  const CheckResult r = f.checker_ref().check(at_rest(robot::kReadyPose), 0.08, chunk);
  ASSERT_FALSE(r.verdict.accepted);
  EXPECT_EQ(r.verdict.reason, Reason::kUnreachable) << verdict_summary(r.verdict);
  EXPECT_EQ(r.verdict.chunk_index, 1);
  EXPECT_EQ(r.path.waypoint_count(), 0);  // nothing to follow
}

// A TCP pose close in front of the shoulder: the elbow would have to fold
// past joint 4's lower limit.
TEST(ChunkCheck, PastAJointLimitIsReportedWithTheJoint) {
  Fixture f = make(table_only());
  const std::vector<ChunkPose> chunk = {down_pose(0.1, 0.0, 1.1), down_pose(-0.15, 0.0, 1.052)};
  const CheckResult r = f.checker_ref().check(at_rest(robot::kReadyPose), 0.08, chunk);
  ASSERT_FALSE(r.verdict.accepted);
  EXPECT_EQ(r.verdict.reason, Reason::kJointLimit) << verdict_summary(r.verdict);
  EXPECT_EQ(r.verdict.chunk_index, 1);
  EXPECT_STREQ(r.verdict.obstacle, "joint4");
  EXPECT_EQ(r.verdict.obstacle_kind, ObstacleKind::kJointLimit);
}

TEST(ChunkCheck, StartOutsideTheLimitsIsAJointLimit) {
  Fixture f = make(table_only());
  JointVector q = robot::kReadyPose;
  q[3] = 0.1;  // joint 4 must stay below -0.0698
  const CheckResult r = f.checker_ref().check(at_rest(q), 0.08, std::vector<ChunkPose>{down_pose(0.3, 0, 1.0)});
  EXPECT_EQ(r.verdict.reason, Reason::kJointLimit);
  EXPECT_STREQ(r.verdict.obstacle, "joint4");
}

TEST(ChunkCheck, OutsideTheWorkspaceIsRejectedForPosesAndWalls) {
  SceneOptions so = test_scene_options();
  so.workspace = WorkspaceBox{Eigen::Vector3d(-0.1, -0.5, 0.80), Eigen::Vector3d(0.6, 0.5, 1.4)};
  Fixture f = make(table_only(), 0.01, so);
  {
    // A pose beyond x_max.
    const std::vector<ChunkPose> chunk = {down_pose(0.3, 0.0, 1.0), down_pose(0.65, 0.0, 1.0)};
    const CheckResult r = f.checker_ref().check(at_rest(robot::kReadyPose), 0.08, chunk);
    EXPECT_EQ(r.verdict.reason, Reason::kOutsideWorkspace) << verdict_summary(r.verdict);
    EXPECT_EQ(r.verdict.chunk_index, 1);
  }
  {
    // The TCP stays inside, the fingertips go through the floor wall z_min.
    const std::vector<ChunkPose> chunk = {down_pose(0.3, 0.0, 1.0), down_pose(0.3, 0.0, 0.805)};
    const CheckResult r = f.checker_ref().check(at_rest(robot::kReadyPose), 0.08, chunk);
    ASSERT_FALSE(r.verdict.accepted);
    EXPECT_EQ(r.verdict.reason, Reason::kOutsideWorkspace) << verdict_summary(r.verdict);
    EXPECT_EQ(r.verdict.obstacle_kind, ObstacleKind::kWall);
    EXPECT_STREQ(r.verdict.obstacle, "z_min");
    EXPECT_EQ(r.verdict.chunk_index, 1);
  }
}

TEST(ChunkCheck, NonFiniteInputIsAVerdict) {
  Fixture f = make(table_only());
  std::vector<ChunkPose> chunk = {down_pose(0.3, 0.0, 1.0), down_pose(0.3, 0.1, 1.0)};
  chunk[1].position.y() = std::nan("");
  CheckResult r = f.checker_ref().check(at_rest(robot::kReadyPose), 0.08, chunk);
  EXPECT_EQ(r.verdict.reason, Reason::kNonFiniteInput);
  EXPECT_EQ(r.verdict.chunk_index, 1);
  chunk[1] = down_pose(0.3, 0.1, 1.0);
  chunk[0].quaternion_xyzw = Eigen::Vector4d::Zero();
  r = f.checker_ref().check(at_rest(robot::kReadyPose), 0.08, chunk);
  EXPECT_EQ(r.verdict.reason, Reason::kNonFiniteInput);
  EXPECT_EQ(r.verdict.chunk_index, 0);
  motion::PathStart start = at_rest(robot::kReadyPose);
  start.dq_ds[2] = std::numeric_limits<double>::infinity();
  r = f.checker_ref().check(start, 0.08, std::vector<ChunkPose>{down_pose(0.3, 0, 1)});
  EXPECT_EQ(r.verdict.reason, Reason::kNonFiniteInput);
  EXPECT_EQ(r.verdict.chunk_index, -1);
}

// The elbow folded onto the upper arm: link3 and link5's volumes meet.
TEST(ChunkCheck, SelfCollisionIsReportedWithBothBodies) {
  Fixture f = make(table_only());
  JointVector folded = robot::kReadyPose;
  folded[3] = -3.05;
  folded[5] = 0.5;
  const Eigen::Isometry3d tcp = rlbench_default_base() * robot::forward_kinematics(folded).tcp;
  const Eigen::Quaterniond q(tcp.linear());
  ChunkPose pose;
  pose.position = tcp.translation();
  pose.quaternion_xyzw = Eigen::Vector4d(q.x(), q.y(), q.z(), q.w());
  // Seeded next to the folded state, so IK lands on it.
  JointVector near = folded;
  near[3] = -2.3;
  const CheckResult r = f.checker_ref().check(at_rest(near), 0.08, std::vector<ChunkPose>{pose});
  ASSERT_FALSE(r.verdict.accepted);
  EXPECT_EQ(r.verdict.reason, Reason::kSelfCollision) << verdict_summary(r.verdict);
  EXPECT_EQ(r.verdict.obstacle_kind, ObstacleKind::kBody);
  EXPECT_STRNE(r.verdict.body, r.verdict.obstacle);
}

TEST(ChunkCheck, VerdictJsonAndSummaryNameTheFailure) {
  Fixture f = make(table_only());
  const std::vector<ChunkPose> chunk = line_chunk(down_pose(0.3, 0.0, 1.0), down_pose(0.35, 0.0, 0.70), 5);
  const CheckResult r = f.checker_ref().check(at_rest(robot::kReadyPose), 0.08, chunk);
  const std::string json = verdict_json(r.verdict);
  EXPECT_NE(json.find("\"accepted\": false"), std::string::npos) << json;
  EXPECT_NE(json.find("\"reason\": \"collision\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"obstacle\": \"table\""), std::string::npos) << json;
  const std::string line = verdict_summary(r.verdict);
  EXPECT_EQ(line.rfind("rejected: collision of ", 0), 0u) << line;
  EXPECT_EQ(line.find('\n'), std::string::npos);
}

TEST(ChunkCheck, MarginOutOfRangeIsAnError) {
  const Scene scene = Scene::build(table_only(), robot::kReadyPose, 0.08, test_scene_options()).value();
  CheckOptions o;
  o.margin = 0.0;
  EXPECT_FALSE(ChunkChecker::create(scene, o).is_ok());
  o.margin = std::nan("");
  EXPECT_FALSE(ChunkChecker::create(scene, o).is_ok());
}
}  // namespace
}  // namespace i2a::safety

namespace i2a::safety {
namespace {

using namespace i2a::safety::testing;

// A chunk that replaces a running one starts from a moving state: the blend
// from the running motion (here: the hand still moving down towards a box)
// is part of the checked path. The same chunk from rest is free.
TEST(ChunkCheck, MovingStartBlendIsPartOfTheCheckedPath) {
  std::vector<Eigen::Vector3d> cloud;
  add_table(&cloud);
  add_box(&cloud, Eigen::Vector3d(0.35, 0.0, 0.80), Eigen::Vector3d(0.1, 0.1, 0.1));  // top at 0.85
  const ChunkPose here = down_pose(0.35, 0.0, 0.89);
  Eigen::Isometry3d target = Eigen::Isometry3d::Identity();
  target.linear() = Eigen::Quaterniond(here.quaternion_xyzw[3], here.quaternion_xyzw[0], here.quaternion_xyzw[1],
                                       here.quaternion_xyzw[2]).toRotationMatrix();
  target.translation() = here.position;
  const IkResult ik = solve_ik(robot::RobotModel::kPanda, rlbench_default_base().inverse() * target, robot::kReadyPose);
  ASSERT_EQ(ik.outcome, IkOutcome::kSolved);
  const Scene scene = Scene::build(cloud, ik.q, 0.08, test_scene_options()).value();
  ChunkChecker checker = ChunkChecker::create(scene, CheckOptions{}).value();
  const std::vector<ChunkPose> up = {down_pose(0.35, 0.0, 1.0), down_pose(0.30, 0.1, 1.05)};
  EXPECT_TRUE(checker.check(at_rest(ik.q), 0.08, up).verdict.accepted);
  // Joint velocity (per unit s) that moves the TCP straight down.
  const robot::Jacobian j = robot::tcp_jacobian(ik.q);
  Eigen::Matrix<double, 6, 1> down = Eigen::Matrix<double, 6, 1>::Zero();
  down[2] = -1.0;
  const Eigen::Matrix<double, 7, 1> dq = j.transpose() * (j * j.transpose()).ldlt().solve(down);
  motion::PathStart moving = at_rest(ik.q);
  for (int k = 0; k < robot::kArmDof; ++k) moving.dq_ds[k] = 2.0 * dq[k] / dq.norm();
  const CheckResult r = checker.check(moving, 0.08, up, 0.5);
  // The path first dips towards the box, as the running motion would.
  double lowest = 10.0;
  for (int i = 0; i <= 200; ++i) lowest = std::min(lowest, scene_tcp(r.path.position(r.path.length() * i / 200)).z());
  EXPECT_LT(lowest, here.position.z() - 0.01);
  ASSERT_FALSE(r.verdict.accepted) << "lowest TCP z " << lowest;
  EXPECT_EQ(r.verdict.reason, Reason::kCollision) << verdict_summary(r.verdict);
  EXPECT_EQ(r.verdict.chunk_index, 0);
}

// check_path runs the same densification and per-state checks on a given
// path: on the path check() built from a chunk it gives the same verdict.
TEST(ChunkCheck, CheckPathOfTheBuiltPathGivesTheSameVerdict) {
  std::vector<Eigen::Vector3d> cloud;
  add_table(&cloud);
  add_box(&cloud, Eigen::Vector3d(0.35, 0.0, 0.80), Eigen::Vector3d(0.1, 0.1, 0.1));  // top at 0.85
  const Scene scene = Scene::build(cloud, robot::kReadyPose, 0.08, test_scene_options()).value();
  ChunkChecker checker = ChunkChecker::create(scene, CheckOptions{}).value();
  const std::vector<std::vector<ChunkPose>> chunks = {
      {down_pose(0.25, -0.2, 1.0), down_pose(0.45, -0.2, 1.0)},  // free
      {down_pose(0.35, -0.2, 0.88), down_pose(0.35, 0.2, 0.88)},  // through the box top
      {down_pose(0.30, 0.1, 0.95), down_pose(0.30, 0.1, 0.70)},  // into the table
  };
  int rejected = 0;
  for (size_t i = 0; i < chunks.size(); ++i) {
    SCOPED_TRACE("chunk " + std::to_string(i));
    const CheckResult r = checker.check(at_rest(robot::kReadyPose), 0.08, chunks[i]);
    ASSERT_GT(r.path.waypoint_count(), 0);
    const Verdict v = checker.check_path(r.path, PathGripper{0.08, {}});
    EXPECT_EQ(v.accepted, r.verdict.accepted) << verdict_summary(v);
    EXPECT_EQ(v.reason, r.verdict.reason);
    EXPECT_STREQ(v.body, r.verdict.body);
    if (!v.accepted) {
      EXPECT_EQ(v.s, r.verdict.s);
      EXPECT_EQ(r.waypoint_chunk_index[static_cast<size_t>(v.chunk_index)], r.verdict.chunk_index);
      ++rejected;
    } else {
      EXPECT_EQ(v.states_checked, r.verdict.states_checked);
    }
  }
  EXPECT_EQ(rejected, 2);
}

TEST(ChunkCheck, CheckPathRefusesBadGripperEventsAndAnEmptyPath) {
  std::vector<Eigen::Vector3d> cloud;
  add_table(&cloud);
  const Scene scene = Scene::build(cloud, robot::kReadyPose, 0.08, test_scene_options()).value();
  ChunkChecker checker = ChunkChecker::create(scene, CheckOptions{}).value();
  const CheckResult r =
      checker.check(at_rest(robot::kReadyPose), 0.08, std::vector<ChunkPose>{down_pose(0.3, 0.0, 1.1), down_pose(0.3, 0.1, 1.1)});
  ASSERT_TRUE(r.verdict.accepted);
  const int n = r.path.waypoint_count();
  using Kind = GripperEvent::Kind;
  const std::vector<std::vector<GripperEvent>> bad = {
      {{n, Kind::kOpen, 0.08}},                       // past the last waypoint
      {{-2, Kind::kClose, 0.0}},                      // before the start
      {{1, Kind::kOpen, 0.08}, {0, Kind::kOpen, 0.08}},  // out of order
      {{0, Kind::kOpen, std::nan("")}},               // NaN width
      {{0, Kind::kOpen, 0.2}},                        // wider than the gripper
  };
  for (const auto& events : bad) {
    const Verdict v = checker.check_path(r.path, PathGripper{0.04, events});
    EXPECT_FALSE(v.accepted);
    EXPECT_EQ(v.reason, Reason::kNonFiniteInput);
    EXPECT_STREQ(v.body, "gripper_event");
  }
  const std::vector<GripperEvent> good = {{-1, Kind::kOpen, 0.08}, {0, Kind::kClose, 0.0}, {n - 1, Kind::kOpen, 0.06}};
  EXPECT_TRUE(checker.check_path(r.path, PathGripper{0.04, good}).accepted);
  EXPECT_FALSE(checker.check_path(r.path, PathGripper{std::nan(""), {}}).accepted);
  EXPECT_FALSE(checker.check_path(motion::JointPath{}, PathGripper{}).accepted);
}

}  // namespace
}  // namespace i2a::safety
