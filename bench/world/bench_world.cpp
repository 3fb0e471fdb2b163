// World benchmarks, each with a baseline measured in the same run:
//   Render/N          a generated scene with the robot at the policy's size N
//   RenderBruteForce  the same picture with every pixel tested against every
//                     primitive (no projected-box culling): the baseline the
//                     culling is measured against
//   WorldStep         one world step (kinematics, gripper, contacts) while
//                     the gripper holds the object
//   ForwardKinematics the step's own FK alone: the floor a step cannot beat
// Run: build/<dir>/bench/world/bench_world --benchmark_repetitions=10
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "robot/franka_collision_model.h"
#include "robot/franka_model.h"
#include "world/expert.h"
#include "world/front_camera.h"
#include "world/renderer.h"

namespace {

using namespace i2a;
using namespace i2a::world;

double p99(const std::vector<double>& v) {
  std::vector<double> s = v;
  std::sort(s.begin(), s.end());
  const size_t rank = static_cast<size_t>(std::ceil(0.99 * static_cast<double>(s.size())));
  return s[std::min(s.size(), std::max<size_t>(rank, 1)) - 1];
}
double worst(const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()); }

struct Fixture {
  Scene scene;
  ExpertPlan plan;
  RobotDrawing robot;
};

const Fixture& fixture() {
  static const Fixture f = [] {
    Fixture x;
    x.scene = generate_scene(7, 0).value();
    x.plan = plan_expert(x.scene, known_t_obj(x.scene)).value();
    x.robot.frames = robot::forward_kinematics(x.plan.joints[0], robot_base_pose());
    return x;
  }();
  return f;
}

void BM_Render(benchmark::State& state) {
  const Fixture& f = fixture();
  Renderer r = Renderer::create(static_cast<int>(state.range(0))).value();
  RenderedView v = r.make_view();
  for (auto _ : state) {
    r.render(f.scene, &f.robot, &v);
    benchmark::DoNotOptimize(v.rgb.data());
  }
}

// Every pixel against every object, capsule and finger box.
void BM_RenderBruteForce(benchmark::State& state) {
  const Fixture& f = fixture();
  const int n = static_cast<int>(state.range(0));
  const goal::RigidTransform c2w = front_camera_to_world();
  const goal::Intrinsics k = front_intrinsics(n);
  std::vector<float> depth(static_cast<size_t>(n) * n);
  const robot::BodyPoses poses = robot::body_poses(f.robot.frames, f.robot.opening);
  for (auto _ : state) {
    for (int v = 0; v < n; ++v) {
      for (int u = 0; u < n; ++u) {
        const Eigen::Vector3d d = c2w.R * Eigen::Vector3d((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
        double best = 1e9;
        for (int o = 0; o < f.scene.object_count; ++o) {
          const Object& obj = f.scene.objects[o];
          const Eigen::Matrix3d rt = obj.pose.linear().transpose();
          const std::optional<RayHit> h = ray_hit(obj.shape, rt * (c2w.t - obj.pose.translation()), rt * d);
          if (h) best = std::min(best, h->t);
        }
        const double inv = 1.0 / d.norm();
        for (const robot::Capsule& c : robot::arm_capsules()) {
          const Eigen::Isometry3d& p = poses[static_cast<int>(c.body)];
          const std::optional<RayHit> h = ray_hit_capsule(p * c.a, p * c.b, c.radius, c2w.t, d * inv);
          if (h) best = std::min(best, h->t * inv);
        }
        for (const robot::FingerBox& b : robot::finger_boxes()) {
          Eigen::Isometry3d p = poses[static_cast<int>(b.body)];
          p.translation() += p.linear() * b.center;
          const Eigen::Matrix3d rt = p.linear().transpose();
          const std::optional<RayHit> h = ray_hit_centred_box(b.half_extent, rt * (c2w.t - p.translation()), rt * d);
          if (h) best = std::min(best, h->t);
        }
        depth[static_cast<size_t>(v) * n + u] = static_cast<float>(best);
      }
    }
    benchmark::DoNotOptimize(depth.data());
  }
}

// Steps along the lift segment with the object held (the busiest case:
// robot contacts plus the held object's).
void BM_WorldStep(benchmark::State& state) {
  const Fixture& f = fixture();
  WorldSim w = WorldSim::create(f.scene, f.plan.joints[1], robot::kMaxGripperOpening).value();
  for (int i = 0; i < 100 && w.held() < 0; ++i) w.step(f.plan.joints[1], 0.0, 0.02);
  const robot::JointVector a = f.plan.joints[1], b = f.plan.joints[2];
  int i = 0;
  for (auto _ : state) {
    robot::JointVector q;
    const double s = (i++ % 1000) / 1000.0;
    for (int j = 0; j < robot::kArmDof; ++j) q[j] = a[j] + (b[j] - a[j]) * s;
    benchmark::DoNotOptimize(w.step(q, 0.0, 0.001));
  }
  state.counters["held"] = w.held() >= 0 ? 1 : 0;
}

void BM_ForwardKinematics(benchmark::State& state) {
  const Fixture& f = fixture();
  const robot::JointVector a = f.plan.joints[1], b = f.plan.joints[2];
  int i = 0;
  for (auto _ : state) {
    robot::JointVector q;
    const double s = (i++ % 1000) / 1000.0;
    for (int j = 0; j < robot::kArmDof; ++j) q[j] = a[j] + (b[j] - a[j]) * s;
    const robot::LinkFrames fr = robot::forward_kinematics(q, robot_base_pose());
    benchmark::DoNotOptimize(robot::body_poses(fr, 0.04)[8].data());
  }
}

void stats(benchmark::internal::Benchmark* b) {
  b->ComputeStatistics("p99", [](const std::vector<double>& v) { return p99(v); })
      ->ComputeStatistics("worst", [](const std::vector<double>& v) { return worst(v); });
}

BENCHMARK(BM_Render)->Name("Render")->Arg(128)->Arg(256)->Unit(benchmark::kMillisecond)->Apply(stats);
BENCHMARK(BM_RenderBruteForce)->Name("RenderBruteForce")->Arg(128)->Arg(256)->Unit(benchmark::kMillisecond)->Apply(stats);
BENCHMARK(BM_WorldStep)->Name("WorldStep")->Unit(benchmark::kMicrosecond)->Apply(stats);
BENCHMARK(BM_ForwardKinematics)->Name("ForwardKinematics")->Unit(benchmark::kMicrosecond)->Apply(stats);

}  // namespace

BENCHMARK_MAIN();
