// The Panda and the FR3 through robot::ArmModel check exactly as they did
// when the check knew only the Franka: on a seeded set of chunks (free,
// colliding, self-colliding, out of reach, out of the workspace, holding an
// object), every verdict field, the failure's s and t, the IK solutions and
// the built path are bit-identical to a digest recorded by the Franka-only
// code (commit c6b123d, tests/safety/golden/franka_check_digest.txt).
//
// Regenerate (only when a change of the check's results is intended and
// explained): I2A_WRITE_SAFETY_GOLDEN=<file> franka_equivalence_test.
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include <gtest/gtest.h>

#include "common/splitmix64.h"
#include "robot/franka_kinematics.h"
#include "safety/inverse_kinematics.h"
#include "tests/safety/safety_test_util.h"
#include "tests/test_paths.h"

namespace i2a::safety {
namespace {

using namespace i2a::safety::testing;
using robot::JointVector;

// FNV-1a over the bits of doubles: the digest of what is too long to print.
struct BitHash {
  uint64_t h = 1469598103934665603ULL;
  void add(double x) {
    uint64_t bits;
    std::memcpy(&bits, &x, sizeof bits);
    for (int k = 0; k < 8; ++k) {
      h ^= (bits >> (8 * k)) & 0xffu;
      h *= 1099511628211ULL;
    }
  }
};

template <class Model>
void select_model(Model* model, bool fr3) {
  if constexpr (std::is_same_v<Model, robot::RobotModel>) {
    *model = fr3 ? robot::RobotModel::kFr3 : robot::RobotModel::kPanda;
  } else {
    *model = robot::franka_arm(fr3 ? robot::RobotModel::kFr3 : robot::RobotModel::kPanda);
  }
}

std::string verdict_line(const Verdict& v) {
  char buf[512];
  std::snprintf(buf, sizeof buf, "accepted %d reason %s index %d s %a t %a body %s obstacle %s:%s where %a %a %a states %d",
                v.accepted ? 1 : 0, reason_name(v.reason), v.chunk_index, v.s, v.t, v.body,
                obstacle_kind_name(v.obstacle_kind), v.obstacle, v.where.x(), v.where.y(), v.where.z(),
                v.states_checked);
  return buf;
}

ChunkPose tilted_pose(const Eigen::Vector3d& p, double yaw, double tilt_x, double tilt_y, double openness) {
  const Eigen::Quaterniond q = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(tilt_y, Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(tilt_x, Eigen::Vector3d::UnitX()) *
                               Eigen::Quaterniond(Eigen::AngleAxisd(robot::kPi, Eigen::Vector3d::UnitX()));
  ChunkPose c;
  c.position = p;
  c.quaternion_xyzw = Eigen::Vector4d(q.x(), q.y(), q.z(), q.w());
  c.openness = openness;
  return c;
}

std::vector<Eigen::Vector3d> obstacle_cloud() {
  std::vector<Eigen::Vector3d> cloud;
  add_table(&cloud);
  add_box(&cloud, Eigen::Vector3d(0.35, 0.18, 0.82), Eigen::Vector3d(0.08, 0.08, 0.14), 0.005);
  add_box(&cloud, Eigen::Vector3d(0.22, -0.22, 0.86), Eigen::Vector3d(0.06, 0.10, 0.22), 0.005);
  return cloud;
}

// One case: a start near the ready pose, a random walk of TCP poses (a few
// long jumps), checked as a chunk and then, when a path was built, as a
// path with the gripper's events.
std::string run_case(SplitMix64& rng, const Scene& scene, bool fr3, double opening, int index, bool joint_space = false) {
  CheckOptions co;
  select_model(&co.model, fr3);
  co.margin = 0.005 + 0.015 * rng.uniform();
  ChunkChecker checker = ChunkChecker::create(scene, co).value();
  JointVector q = robot::kReadyPose;
  for (double& x : q) x += 0.25 * rng.normal();
  q[3] = std::min(q[3], -0.3);
  q[5] = std::max(q[5], 0.6);
  Eigen::Vector3d p = (scene.options().base * robot::forward_kinematics(q).tcp).translation();
  const int length = 2 + static_cast<int>(rng.below(10));
  std::vector<ChunkPose> chunk;
  double yaw = 0.0;
  if (joint_space) {
    // The TCP poses of a straight joint-space move to a random state in
    // the limits: reachable poses whose path folds the arm, meets the
    // table or itself.
    const robot::ArmModel& arm = robot::franka_arm(fr3 ? robot::RobotModel::kFr3 : robot::RobotModel::kPanda);
    JointVector end;
    for (int j = 0; j < robot::kArmDof; ++j) end[j] = arm.lower[j] + (arm.upper[j] - arm.lower[j]) * rng.uniform();
    for (int i = 1; i <= length; ++i) {
      JointVector qi;
      for (int j = 0; j < robot::kArmDof; ++j) qi[j] = q[j] + (end[j] - q[j]) * i / length;
      const Eigen::Isometry3d t = scene.options().base * robot::forward_kinematics(qi).tcp;
      const Eigen::Quaterniond r(t.linear());
      ChunkPose c;
      c.position = t.translation();
      c.quaternion_xyzw = Eigen::Vector4d(r.x(), r.y(), r.z(), r.w());
      c.openness = 1.0;
      chunk.push_back(c);
    }
  }
  for (int i = 0; i < length && !joint_space; ++i) {
    // One draw per statement: the order of a call's arguments is the
    // compiler's (GCC and clang differ), the digest must not depend on it.
    const double reach = rng.below(8) == 0 ? 0.35 : 0.05;
    const double dx = reach * (2 * rng.uniform() - 1);
    const double dy = reach * (2 * rng.uniform() - 1);
    const double dz = reach * (2 * rng.uniform() - 1);
    // Drifting forward and down, towards the boxes and the table.
    p += Eigen::Vector3d(0.025 + dx, dy, -0.045 + dz);
    yaw += 0.2 * (2 * rng.uniform() - 1);
    const double tilt_x = 0.2 * (2 * rng.uniform() - 1);
    const double tilt_y = 0.2 * (2 * rng.uniform() - 1);
    const double openness = rng.below(3) == 0 ? 0.0 : 1.0;
    chunk.push_back(tilted_pose(p, yaw, tilt_x, tilt_y, openness));
  }
  motion::PathStart start = at_rest(q);
  const double speed = rng.below(2) == 0 ? 0.0 : 0.3 * rng.uniform();
  const CheckResult r = checker.check(start, opening, chunk, speed, 0.0);
  BitHash ik;
  for (int k = 0; k < r.ik_count; ++k) {
    for (double x : r.ik_solutions[static_cast<size_t>(k)]) ik.add(x);
  }
  BitHash path;
  const int waypoints = r.path.waypoint_count();
  if (waypoints > 0) {
    path.add(r.path.length());
    for (int k = 0; k <= 16; ++k) {
      for (double x : r.path.position(r.path.length() * k / 16)) path.add(x);
    }
  }
  std::ostringstream line;
  char head[160];
  std::snprintf(head, sizeof head, "case %d %s L %d ik %d %016" PRIx64 " waypoints %d %016" PRIx64 " | ", index,
                fr3 ? "fr3" : "panda", length, r.ik_count, ik.h, waypoints, path.h);
  line << head << verdict_line(r.verdict);
  if (waypoints > 0) {
    const GripperEvent events[2] = {GripperEvent{0, GripperEvent::Kind::kClose, 0.0},
                                    GripperEvent{waypoints - 1, GripperEvent::Kind::kOpen, 0.08}};
    const Verdict pv = checker.check_path(r.path, PathGripper{opening, events}, speed, 0.0);
    line << " | path " << verdict_line(pv);
  }
  return line.str();
}

std::vector<std::string> digest() {
  std::vector<std::string> lines;
  SplitMix64 rng(20261216);
  SceneOptions so = test_scene_options();
  so.workspace = WorkspaceBox{Eigen::Vector3d(-0.35, -0.6, 0.76), Eigen::Vector3d(0.8, 0.6, 1.6)};
  const std::vector<Eigen::Vector3d> cloud = obstacle_cloud();
  const Scene scene = Scene::build(cloud, robot::kReadyPose, 0.08, so).value();
  for (int i = 0; i < 40; ++i) lines.push_back(run_case(rng, scene, i % 4 == 3, 0.08, i));
  // Holding: a given 4 cm cube at the TCP of the ready pose.
  std::vector<Eigen::Vector3d> held;
  const Eigen::Vector3d tcp = scene_tcp(robot::kReadyPose);
  add_box(&held, tcp, Eigen::Vector3d(0.03, 0.03, 0.03), 0.005);
  std::vector<Eigen::Vector3d> with_held = cloud;
  with_held.insert(with_held.end(), held.begin(), held.end());
  SceneOptions ho = so;
  ho.held = HeldObjectSource::kGiven;
  const Scene holding = Scene::build(with_held, robot::kReadyPose, 0.03, ho, held).value();
  for (int i = 40; i < 52; ++i) lines.push_back(run_case(rng, holding, i % 4 == 3, 0.03, i));
  // Joint-space moves without walls: the table, the boxes and the arm itself.
  SceneOptions open = test_scene_options();
  const Scene unwalled = Scene::build(cloud, robot::kReadyPose, 0.08, open).value();
  open.held = HeldObjectSource::kGiven;
  const Scene unwalled_holding = Scene::build(with_held, robot::kReadyPose, 0.03, open, held).value();
  for (int i = 52; i < 84; ++i) {
    lines.push_back(run_case(rng, i < 76 ? unwalled : unwalled_holding, i % 4 == 3, i < 76 ? 0.08 : 0.03, i, true));
  }
  return lines;
}

std::string golden_path() { return i2a::testing::source_dir() + "/tests/safety/golden/franka_check_digest.txt"; }

TEST(FrankaEquivalence, VerdictsPathsAndIkAreBitIdenticalToTheFrankaOnlyCheck) {
  const std::vector<std::string> lines = digest();
  if (const char* out = std::getenv("I2A_WRITE_SAFETY_GOLDEN"); out != nullptr && *out != '\0') {
    std::ofstream f(out);
    for (const std::string& l : lines) f << l << "\n";
    GTEST_SKIP() << "wrote " << lines.size() << " lines to " << out;
  }
  std::ifstream f(golden_path());
  ASSERT_TRUE(f.good()) << "missing golden digest " << golden_path();
  std::vector<std::string> expected;
  for (std::string l; std::getline(f, l);) {
    if (!l.empty()) expected.push_back(l);
  }
  ASSERT_EQ(lines.size(), expected.size());
  int accepted = 0, rejected = 0;
  for (size_t i = 0; i < lines.size(); ++i) {
    EXPECT_EQ(lines[i], expected[i]) << "case " << i;
    (lines[i].find("| accepted 1") != std::string::npos ? accepted : rejected) += 1;
  }
  // The set exercises both outcomes (the digest's reasons show which).
  EXPECT_GT(accepted, 5);
  EXPECT_GT(rejected, 5);
}

}  // namespace
}  // namespace i2a::safety
