// Benchmarks of the goal stage (Google Benchmark).
//
//   GoalAssembly/1024   scene -> P_G -> 256x256 goal RGB + xyz with the depth
//                       test (budget 300 ms), steady state: result and
//                       workspace reused (goal_workspace.h); baseline: the
//                       same assembly with the release's last-point-wins
//                       projection.
//   GoalAssemblyFirstCall/1024  the same from a fresh result and workspace
//                       every time (what every call cost before the reuse).
//   DepthDecode/1024    RLBench RGB-packed depth -> metres.
//   Register50k/threads correspondence-free registration of a 50k-point
//                       source (70 % partial view + noise, 30 % outliers)
//                       onto a 50k-point target (budget 100 ms on 2 cores);
//                       baseline: one exact nearest-neighbour pass of the
//                       source over the target (tree build included), the
//                       cost of scoring a single pose.
//
// Inputs are the shared RLBench data when I2A_SHARED_DIR holds it
// (phone_on_base), else a synthetic scene / object of the same sizes. Every
// benchmark reports median, p99 and worst over its repetitions (p99 is the
// nearest-rank percentile: with 20 repetitions it is the worst but one).
//
// Run: build-X/bench/goal/bench_goal --benchmark_repetitions=20 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "goal/depth_image.h"
#include "goal/goal_stage.h"
#include "goal/kd_tree.h"
#include "goal/kabsch.h"
#include "goal/mask_image.h"
#include "goal/ply_io.h"
#include "goal/random.h"
#include "goal/registration.h"
#include "tests/goal/goal_test_util.h"
#include "tests/goal/registration_trials.h"

namespace {

using namespace i2a::goal;
using i2a::Result;
using i2a::Status;

std::string shared() { return testing::rlbench_dir(); }

double p99(const std::vector<double>& v) {
  std::vector<double> s = v;
  std::sort(s.begin(), s.end());
  const size_t rank = static_cast<size_t>(std::ceil(0.99 * static_cast<double>(s.size())));
  return s[std::min(s.size(), std::max<size_t>(rank, 1)) - 1];
}
double worst(const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()); }

// --- goal assembly -----------------------------------------------------------

struct AssemblyInputs {
  GoalInputs in;
  RigidTransform pose;
  cv::Mat action;
  cv::Mat encoded_depth;
};

const AssemblyInputs& assembly_inputs() {
  static const AssemblyInputs a = [] {
    AssemblyInputs x;
    const std::string dir = shared();
    if (!dir.empty()) {
      x.in.rgb_bgr = cv::imread(dir + "/image/rgb/phone_on_base.png", cv::IMREAD_COLOR);
      x.encoded_depth = cv::imread(dir + "/image/depth/phone_on_base.png", cv::IMREAD_UNCHANGED);
      x.in.depth = decode_depth(x.encoded_depth, DepthEncoding::kRlbench, "depth").value();
      x.in.anchor_mask = load_mask(dir + "/imagined/phone_on_base/ref/rgb_segmented.png", 1024, 1024, "anchor mask").value();
      x.in.object_cloud = read_ply(dir + "/imagined/phone_on_base/pcd.ply").value();
      x.in.scale2 = 3.0;
    } else {
      const testing::SyntheticView v = testing::render_view(
          {{{0.30, 0.10, 0.80}, {0.16, 0.12, 0.10}, 0.3, {200, 40, 30}, 1, true}, {{0.22, -0.18, 0.78}, {0.05, 0.10, 0.06}, -0.4, {235, 235, 235}, 2, false}},
          1024);
      x.in.rgb_bgr = v.rgb_bgr;
      x.in.depth = v.depth;
      x.encoded_depth = encode_rlbench_depth(v.depth);
      x.in.anchor_mask = mask_from_image(v.label == 1, 1024, 1024, "anchor", "anchor mask").value();
      PointCloud c = testing::box_surface({0.16, 0.12, 0.10}, 0.0012);  // ~50k points
      x.in.object_cloud = c;
      x.in.scale2 = 1.0;
      x.action = v.label == 2;
      x.action /= 255;
    }
    x.in.intrinsics = rlbench_front_intrinsics(1024);
    x.in.camera_to_world = testing::rlbench_extrinsic();
    x.in.size = 256;
    // A pose in front of the camera (what it is does not change the work).
    x.pose = RigidTransform{Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.0, 0.1, 1.2)};
    if (x.action.empty()) x.action = cv::Mat::zeros(1024, 1024, CV_8UC1);
    return x;
  }();
  return a;
}

// steady: the result and the workspace are reused across iterations (the
// demo's episode after episode); otherwise each iteration starts afresh,
// as a first call does, and maps every large buffer anew.
void run_assembly(benchmark::State& state, bool depth_test, bool steady) {
  const AssemblyInputs& a = assembly_inputs();
  GoalOptions opt;
  opt.depth_test = depth_test;
  GoalResult kept;
  GoalWorkspace workspace;
  if (steady) {
    // Warm-up outside the timing: the first call plans the buffers.
    if (const Status s = assemble_goal(a.in, a.pose, a.action, opt, &kept, &workspace); !s.is_ok()) {
      state.SkipWithError(s.message().c_str());
      return;
    }
  }
  for (auto _ : state) {
    GoalResult fresh;
    GoalWorkspace fresh_ws;
    GoalResult* r = steady ? &kept : &fresh;
    const Status s = assemble_goal(a.in, a.pose, a.action, opt, r, steady ? &workspace : &fresh_ws);
    if (!s.is_ok()) {
      state.SkipWithError(s.message().c_str());
      break;
    }
    benchmark::DoNotOptimize(r->goal_image.filled);
  }
  state.counters["points"] = static_cast<double>(a.in.depth.total() + a.in.object_cloud.size());
  state.counters["huge_page_advice"] = static_cast<double>(workspace.huge_page_advice);
}

void BM_GoalAssembly(benchmark::State& state) { run_assembly(state, true, true); }
void BM_GoalAssemblyFirstCall(benchmark::State& state) { run_assembly(state, true, false); }
void BM_GoalAssemblyReleaseProjection(benchmark::State& state) { run_assembly(state, false, true); }

void BM_DepthDecode(benchmark::State& state) {
  const AssemblyInputs& a = assembly_inputs();
  for (auto _ : state) {
    Result<cv::Mat> d = decode_depth(a.encoded_depth, DepthEncoding::kRlbench, "depth");
    benchmark::DoNotOptimize(d.value().data);
  }
}

// --- registration ------------------------------------------------------------

struct RegInputs {
  std::vector<Eigen::Vector3d> source, target;
  RigidTransform truth;  // source -> target
};

const RegInputs& reg_inputs() {
  static const RegInputs r = [] {
    std::vector<Eigen::Vector3d> cloud;
    const std::string dir = shared();
    if (!dir.empty()) cloud = read_ply(dir + "/imagined/phone_on_base/pcd.ply").value().points;
    if (cloud.size() < 50000) cloud = testing::synthetic_object();
    cloud.resize(50000);
    RegInputs x;
    // Target: all 50k points at 0.25 m; source: 70 % of them on one side
    // of a plane, noise, moved, plus outliers up to 50k points.
    const Aabb box = compute_aabb(cloud);
    const double s = 0.25 / box.extent().maxCoeff();
    for (const auto& p : cloud) x.target.push_back((p - box.center()) * s);
    SplitMix64 rng(42);
    const RigidTransform t{axis_angle(Eigen::Vector3d(0.2, 1, -0.4), 1.3), Eigen::Vector3d(0.05, -0.1, 0.12)};
    x.truth = t;
    const Eigen::Vector3d view = Eigen::Vector3d(1, 0.3, -0.2).normalized();
    std::vector<double> proj;
    for (const auto& p : x.target) proj.push_back(p.dot(view));
    std::vector<double> sorted = proj;
    std::nth_element(sorted.begin(), sorted.begin() + 15000, sorted.end());
    for (size_t i = 0; i < x.target.size(); ++i) {
      if (proj[i] < sorted[15000]) continue;
      x.source.push_back(t.inverse().apply(x.target[i] + 0.001 * Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal())));
    }
    const Aabb sb = compute_aabb(x.source);
    while (x.source.size() < 50000) {
      const Eigen::Vector3d u(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5);
      x.source.push_back(sb.center() + u.cwiseProduct(1.5 * sb.extent()));
    }
    for (size_t i = x.source.size() - 1; i > 0; --i) std::swap(x.source[i], x.source[rng.below(i + 1)]);
    // The benchmark times a registration that succeeds: say so once.
    RegistrationOptions opt;
    opt.inlier_distance = 0.004;
    Result<RegistrationResult> check = register_clouds(x.source, x.target, opt);
    if (check.is_ok()) {
      std::fprintf(stderr, "Register50k input: %zu source / %zu target points; estimate: fitness %.3f, rotation error %.3f deg\n", x.source.size(),
                   x.target.size(), check.value().fitness, rotation_angle_between(check.value().transform.R, t.R) * 180.0 / M_PI);
    } else {
      std::fprintf(stderr, "Register50k input: registration failed: %s\n", check.status().message().c_str());
    }
    return x;
  }();
  return r;
}

void BM_Register50k(benchmark::State& state) {
  const RegInputs& x = reg_inputs();
  RegistrationOptions opt;
  opt.inlier_distance = 0.004;
  opt.threads = static_cast<int>(state.range(0));
  for (auto _ : state) {
    Result<RegistrationResult> r = register_clouds(x.source, x.target, opt);
    if (!r.is_ok()) {
      state.SkipWithError(r.status().message().c_str());
      break;
    }
    benchmark::DoNotOptimize(r.value().fitness);
  }
  state.counters["source_points"] = static_cast<double>(x.source.size());
  state.counters["target_points"] = static_cast<double>(x.target.size());
}

void BM_OneNearestNeighbourPass50k(benchmark::State& state) {
  const RegInputs& x = reg_inputs();
  for (auto _ : state) {
    const KdTree tree(x.target);
    std::vector<size_t> idx;
    std::vector<double> d2;
    // At the true pose, as when a converged estimate is scored.
    nearest_all(tree, x.source, nullptr, x.truth.R, x.truth.t, static_cast<int>(state.range(0)), &idx, &d2, 0.004);
    benchmark::DoNotOptimize(d2.data());
  }
}

void BM_ReleaseRandomPairKabsch50k(benchmark::State& state) {
  const RegInputs& x = reg_inputs();
  for (auto _ : state) {
    Result<RigidTransform> r = release_random_pair_kabsch(x.source, x.target, 1);
    benchmark::DoNotOptimize(r.value().t.data());
  }
}

void stats(benchmark::internal::Benchmark* b) {
  b->Unit(benchmark::kMillisecond)
      ->ComputeStatistics("p99", [](const std::vector<double>& v) { return p99(v); })
      ->ComputeStatistics("worst", [](const std::vector<double>& v) { return worst(v); });
}

BENCHMARK(BM_GoalAssembly)->Name("GoalAssembly/1024")->Apply(stats);
BENCHMARK(BM_GoalAssemblyFirstCall)->Name("GoalAssemblyFirstCall/1024")->Apply(stats);
BENCHMARK(BM_GoalAssemblyReleaseProjection)->Name("GoalAssemblyReleaseProjection/1024")->Apply(stats);
BENCHMARK(BM_DepthDecode)->Name("DepthDecode/1024")->Apply(stats);
BENCHMARK(BM_Register50k)->Name("Register50k/threads")->Arg(1)->Arg(2)->UseRealTime()->Apply(stats);
BENCHMARK(BM_OneNearestNeighbourPass50k)->Name("OneNearestNeighbourPass50k/threads")->Arg(1)->Arg(2)->UseRealTime()->Apply(stats);
BENCHMARK(BM_ReleaseRandomPairKabsch50k)->Name("ReleaseRandomPairKabsch50k")->Apply(stats);

}  // namespace

BENCHMARK_MAIN();
