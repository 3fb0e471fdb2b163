// Benchmark of the collision check (safety/), one thread.
//
//   check     a 25-pose chunk (TCP poses 2 cm apart over the table, gripper
//             open) checked end to end: IK of every pose, the JointPath, the
//             densified states, FCL against a 5 mm octree of the scene, the
//             table, self-collision. Budget 2 ms on one core.
//   octree    the 5 mm octree built from 65,536 scene points. Budget 10 ms.
//   baseline  brute force: every capsule and finger box of every state the
//             check visited against every one of the 65,536 points (segment
//             or box distance <= radius + margin), no spatial index.
// Both figures are reported as ratios against the baseline measured in the
// same run (CPUs differ between sessions; absolute times do not compare).
// Scene: the front camera of RLBench's phone_on_base from ../shared; a
// synthetic cloud of boxes on a table when ../shared is absent (said so).
//
// usage: bench_safety [--repetitions N]   (default 30)
#include <algorithm>
#include <chrono>
#include <ctime>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <octomap/OcTree.h>

#include "robot/franka_collision_model.h"
#include "robot/franka_model.h"
#include "safety/chunk_check.h"
#include "safety/inverse_kinematics.h"
#include "safety/scene.h"
#include "tests/safety/rlbench_cloud.h"
#include "tests/safety/safety_test_util.h"

namespace {

using namespace i2a;
using namespace i2a::safety;
namespace st = i2a::safety::testing;
using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// CPU time of this thread: what the work costs when other processes share
// the core (wall time is printed too).
double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

struct Stats {
  double median, p99, worst;
};
Stats stats(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t rank = static_cast<size_t>(std::ceil(0.99 * static_cast<double>(v.size())));
  return {v[v.size() / 2], v[std::max<size_t>(rank, 1) - 1], v.back()};
}

double segment_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (p - (a + t * ab)).norm();
}

// The baseline: how many (state, volume, point) triples are within the
// margin; every point is visited for every volume of every state.
size_t brute_force(const std::vector<robot::JointVector>& states, const Eigen::Isometry3d& base,
                   const std::vector<Eigen::Vector3d>& points, double margin, double opening) {
  size_t hits = 0;
  for (const robot::JointVector& q : states) {
    const robot::BodyPoses poses = robot::body_poses(robot::forward_kinematics(q, base), opening);
    for (const robot::Capsule& c : robot::arm_capsules()) {
      const Eigen::Isometry3d& pose = poses[static_cast<int>(c.body)];
      const Eigen::Vector3d a = pose * c.a, b = pose * c.b;
      const double r = c.radius + margin;
      for (const Eigen::Vector3d& p : points) hits += segment_distance(p, a, b) <= r ? 1 : 0;
    }
    for (const robot::FingerBox& box : robot::finger_boxes()) {
      const Eigen::Isometry3d inv = poses[static_cast<int>(box.body)].inverse();
      for (const Eigen::Vector3d& p : points) {
        const Eigen::Vector3d d = ((inv * p - box.center).cwiseAbs() - box.half_extent).cwiseMax(0.0);
        hits += d.norm() <= margin ? 1 : 0;
      }
    }
  }
  return hits;
}

}  // namespace

int main(int argc, char** argv) {
  int repetitions = 30;
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::string(argv[i]) == "--repetitions") repetitions = std::max(3, std::atoi(argv[i + 1]));
  }
  const std::string depth = st::rlbench_dir() + "/image/depth/phone_on_base.png";
  std::vector<Eigen::Vector3d> cloud;
  robot::JointVector q_scene = st::rlbench_scene_q0();
  SceneOptions so = st::test_scene_options();
  so.robot_filter_margin = 0.06;
  if (std::filesystem::exists(depth)) {
    cloud = st::rlbench_scene_cloud(depth);
    std::printf("scene: RLBench phone_on_base front camera, %zu points\n", cloud.size());
  } else {
    std::printf("scene: ../shared absent (%s): a synthetic cloud of boxes on a table instead\n", depth.c_str());
    st::add_table(&cloud);
    for (int i = 0; i < 12; ++i) {
      st::add_box(&cloud, Eigen::Vector3d(0.15 + 0.05 * (i % 4), -0.3 + 0.2 * (i / 4), 0.80),
                       Eigen::Vector3d(0.04, 0.06, 0.1), 0.0015);
    }
    q_scene = robot::kReadyPose;
  }
  const Scene full = Scene::build(cloud, q_scene, 0.08, so).value();
  // 65,536 obstacle points, evenly spread over the filtered cloud.
  const std::vector<Eigen::Vector3d>& obstacles = full.obstacle_points();
  std::vector<Eigen::Vector3d> points;
  const size_t target = 65536;
  for (size_t i = 0; i < target && !obstacles.empty(); ++i) points.push_back(obstacles[i * obstacles.size() / target]);
  std::printf("obstacle points after table / robot filter: %zu; benchmark set: %zu\n", obstacles.size(), points.size());

  SceneOptions bench_options = so;
  const Scene scene = Scene::build(points, q_scene, 0.08, bench_options).value();
  std::printf("octree: %zu occupied 5 mm leaves\n", scene.stats().occupied_leaves);

  // 25 TCP poses 2 cm apart, above the objects, pointing down; the arm starts
  // at rest on the first.
  const std::vector<ChunkPose> chunk =
      st::line_chunk(st::down_pose(0.10, -0.24, 1.05), st::down_pose(0.30, 0.16, 0.98), 25);
  Eigen::Isometry3d first = Eigen::Isometry3d::Identity();
  first.translation() = chunk[0].position;
  first.linear() = Eigen::Quaterniond(chunk[0].quaternion_xyzw[3], chunk[0].quaternion_xyzw[0],
                                      chunk[0].quaternion_xyzw[1], chunk[0].quaternion_xyzw[2]).toRotationMatrix();
  const IkResult start_ik = solve_ik(robot::RobotModel::kPanda, so.base.inverse() * first, robot::kReadyPose);
  if (start_ik.outcome != IkOutcome::kSolved) {
    std::printf("bench_safety: the first pose is unreachable\n");
    return 1;
  }
  CheckOptions co;
  ChunkChecker checker = ChunkChecker::create(scene, co).value();
  const motion::PathStart start = st::at_rest(start_ik.q);
  CheckResult result = checker.check(start, 0.08, chunk);
  std::printf("chunk: %zu poses, %s\n", chunk.size(), verdict_summary(result.verdict).c_str());

  // The states the check visited, for the baseline: same count, evenly in s.
  std::vector<robot::JointVector> states;
  const int n_states = std::max(1, result.verdict.states_checked);
  for (int i = 0; i < n_states; ++i) {
    states.push_back(result.path.position(result.path.length() * i / std::max(1, n_states - 1)));
  }

  // Wall and thread-CPU milliseconds of each part.
  std::vector<double> check_ms, check_cpu, ik_cpu, octree_ms, octree_cpu, brute_ms, brute_cpu;
  size_t sink = 0;
  for (int r = 0; r < repetitions; ++r) {
    Clock::time_point t0 = Clock::now();
    double c0 = thread_cpu_ms();
    result = checker.check(start, 0.08, chunk);
    check_ms.push_back(ms_since(t0));
    check_cpu.push_back(thread_cpu_ms() - c0);
    sink += static_cast<size_t>(result.verdict.states_checked);
    // The inverse kinematics alone (part of the check above).
    c0 = thread_cpu_ms();
    robot::JointVector seed = start.q;
    for (const ChunkPose& p : chunk) {
      Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
      t.translation() = p.position;
      t.linear() = first.linear();
      const IkResult ik = solve_ik(robot::RobotModel::kPanda, so.base.inverse() * t, seed);
      seed = ik.q;
    }
    ik_cpu.push_back(thread_cpu_ms() - c0);
    sink += static_cast<size_t>(seed[0] > 0.0);
    t0 = Clock::now();
    c0 = thread_cpu_ms();
    const auto tree = build_octree(points, so.resolution);
    octree_ms.push_back(ms_since(t0));
    octree_cpu.push_back(thread_cpu_ms() - c0);
    sink += tree->getNumLeafNodes();
    if (r < std::max(3, repetitions / 5)) {  // the baseline is slow: fewer runs
      t0 = Clock::now();
      c0 = thread_cpu_ms();
      sink += brute_force(states, so.base, points, co.margin, 0.08);
      brute_ms.push_back(ms_since(t0));
      brute_cpu.push_back(thread_cpu_ms() - c0);
    }
  }
  std::printf("states checked: %d (densified from %zu poses)\n", result.verdict.states_checked, chunk.size());
  std::printf("%-34s %10s %10s %10s %12s\n", "ms, one thread", "median", "p99", "worst", "cpu median");
  auto row = [](const char* name, const std::vector<double>& wall, const std::vector<double>& cpu) {
    const Stats w = stats(wall);
    std::printf("%-34s %10.3f %10.3f %10.3f %12.3f\n", name, w.median, w.p99, w.worst, stats(cpu).median);
  };
  row("check, 25-pose chunk", check_ms, check_cpu);
  row("  of which IK (cpu only)", ik_cpu, ik_cpu);
  row("octree build, 65k points", octree_ms, octree_cpu);
  row("brute force, same states", brute_ms, brute_cpu);
  const double b = stats(brute_cpu).median;
  std::printf("ratio check / brute force (cpu):  %.5f\n", stats(check_cpu).median / b);
  std::printf("ratio octree / brute force (cpu): %.5f\n", stats(octree_cpu).median / b);
  std::printf("(checksum %zu)\n", sink);
  return 0;
}
