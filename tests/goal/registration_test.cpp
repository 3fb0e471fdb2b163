// Correspondence-free registration. The proof the issue asks for: known
// rigid motions applied to the real reconstructed clouds
// (imagined/*/pcd.ply), with 1 mm sensor noise, 30 % outliers and 60 %
// partial overlap; T_obj must come back within 1 degree and 2 mm in at least
// 95 % of seeded trials, while the release's random-pair Kabsch, measured on
// the very same trials, fails. Plus: determinism across thread counts, a
// clear failure when nothing fits, degenerate clouds.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>

#include "goal/kabsch.h"
#include "goal/ply_io.h"
#include "goal/registration.h"
#include "tests/goal/goal_test_util.h"
#include "tests/goal/registration_matrix.h"
#include "tests/goal/registration_trials.h"

namespace i2a::goal {
namespace {

struct Tally {
  int trials = 0, ours = 0, release = 0;
};

// Runs `n` seeded trials on `cloud`, printing every trial that misses.
Tally run_trials(const std::string& name, const std::vector<Eigen::Vector3d>& cloud, int n, uint64_t first_seed) {
  Tally t;
  RegistrationOptions opt;
  opt.inlier_distance = 0.004;
  opt.threads = 2;
  for (int k = 0; k < n; ++k) {
    const uint64_t seed = first_seed + static_cast<uint64_t>(k);
    const testing::Trial trial = testing::make_trial(cloud, seed);
    ++t.trials;
    Result<RegistrationResult> r = register_clouds(trial.source, trial.target, opt);
    double ea = 180.0, et = 1.0;
    if (r.is_ok()) {
      ea = testing::rotation_error_deg(trial, r.value().transform);
      et = testing::centroid_error_m(trial, r.value().transform);
    }
    const bool ok = ea < 1.0 && et < 0.002;
    t.ours += ok;
    // The release's estimator on the same sets (its t is a centroid
    // displacement, so compare it with the true one).
    Result<RigidTransform> rel = release_random_pair_kabsch(trial.source, trial.target, seed);
    const double ra = rotation_angle_between(rel.value().R, trial.truth.R) * 180.0 / M_PI;
    const double rt = (rel.value().t - (trial.truth.apply(trial.centroid) - trial.centroid)).norm();
    t.release += ra < 1.0 && rt < 0.002;
    if (!ok) {
      std::printf("  miss: %s seed %llu: rotation error %.3f deg, centroid error %.2f mm, %s\n", name.c_str(),
                  static_cast<unsigned long long>(seed), ea, et * 1000.0, r.is_ok() ? "" : r.status().message().c_str());
    }
  }
  std::printf("%-32s ours %2d/%2d within 1 deg & 2 mm, release random-pair Kabsch %2d/%2d\n", name.c_str(), t.ours, t.trials, t.release, t.trials);
  return t;
}

TEST(Registration, RealReconstructedCloudsUnderNoiseOutliersAndPartialOverlap) {
  const std::string dir = testing::rlbench_dir();
  if (dir.empty()) GTEST_SKIP() << "shared RLBench data not found (set I2A_SHARED_DIR to the shared folder)";
  Tally all;
  uint64_t seed = 1000;
  for (const testing::RlbenchTask& task : testing::rlbench_tasks()) {
    Result<PointCloud> c = read_ply(dir + "/imagined/" + task.task + "/pcd.ply");
    ASSERT_TRUE(c.is_ok()) << c.status().message();
    const Tally t = run_trials(task.task, c.value().points, 15, seed);
    seed += 100;
    all.trials += t.trials;
    all.ours += t.ours;
    all.release += t.release;
  }
  std::printf("all clouds: ours %d/%d (%.1f %%), release %d/%d (%.1f %%)\n", all.ours, all.trials, 100.0 * all.ours / all.trials, all.release,
              all.trials, 100.0 * all.release / all.trials);
  EXPECT_GE(all.ours, static_cast<int>(std::ceil(0.95 * all.trials)));
  EXPECT_LE(all.release, all.trials / 20) << "the release's random pairing should not recover these motions";
}

TEST(Registration, SyntheticObjectUnderNoiseOutliersAndPartialOverlap) {
  // Same protocol on a procedurally built asymmetric object, so that a fresh
  // clone without the shared data still checks the estimator.
  const Tally t = run_trials("synthetic L-shaped object", testing::synthetic_object(), 12, 7);
  EXPECT_GE(t.ours, 11);
  EXPECT_LE(t.release, 0);
}

// Precision on a small object (issue 10, sixth round): a 5 cm L-shape
// seen whole from both sides, 1 mm noise, nothing else wrong, with the
// default polish and with the opt-in metric normals and plane centres
// (RegistrationOptions::normal_radius, plane_centres). Measured on these 8
// cases: mean rotation error 0.58 deg by default, 0.28 deg with the opt-in
// (12 cases at 8 cm: 0.28 and 0.26; without noise 0.12 deg, the offset
// between the two resamples of the synthetic grid).
// I2A_PRECISION_NOISE and I2A_PRECISION_SIZE (metres) vary the experiment.
struct Precision {
  double mean_deg = 0.0, max_deg = 0.0, mean_mm = 0.0;
  int confident = 0;
};

Precision small_object_precision(bool metric_normals, int n) {
  testing::CaseOptions o;
  o.first = o.second = {1.0, 0.0, 0.001};
  if (const char* e = std::getenv("I2A_PRECISION_NOISE")) o.first.noise = o.second.noise = std::atof(e);
  o.min_size = o.max_size = 0.05;
  if (const char* e = std::getenv("I2A_PRECISION_SIZE")) o.min_size = o.max_size = std::atof(e);
  const std::vector<Eigen::Vector3d> cloud = testing::synthetic_object();
  Precision p;
  for (int k = 0; k < n; ++k) {
    const testing::RegistrationCase rc = testing::make_case(cloud, 7000 + static_cast<uint64_t>(k), o);
    const testing::Direction d = testing::forward(rc);
    RegistrationOptions opt;
    opt.inlier_distance = std::max(0.004, rc.size / 100.0);
    opt.threads = 2;
    if (metric_normals) {
      opt.normal_radius = 1.0;
      opt.plane_centres = true;
    }
    Result<RegistrationResult> r = register_clouds(*d.source, *d.target, opt);
    EXPECT_TRUE(r.is_ok()) << r.status().message();
    if (!r.is_ok()) continue;
    const RegistrationResult& v = r.value();
    const double ea = testing::rotation_error_deg(d, v.transform), et = 1000.0 * testing::centroid_error_m(d, v.transform);
    p.mean_deg += ea / n;
    p.mean_mm += et / n;
    p.max_deg = std::max(p.max_deg, ea);
    p.confident += v.verdict == RegistrationVerdict::kConfident;
    std::printf("  case %d: %.3f deg, %.2f mm, %s, both ways %.2f deg, spread %.2f deg, runner-up %.2f at %.0f deg\n", k, ea, et, verdict_name(v.verdict),
                v.both_ways_angle * 180.0 / M_PI, v.polish_spread_angle * 180.0 / M_PI, v.runner_up_fitness, v.runner_up_angle * 180.0 / M_PI);
  }
  std::printf("%.0f cm L-shape, %.1f mm noise, whole on both sides, %s: rotation error mean %.3f deg (max %.3f), centroid error mean %.2f mm, "
              "%d of %d confident\n",
              100.0 * o.min_size, 1000.0 * o.first.noise, metric_normals ? "metric normals + plane centres" : "default polish", p.mean_deg, p.max_deg,
              p.mean_mm, p.confident, n);
  return p;
}

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define I2A_PRECISION_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(undefined_behavior_sanitizer)
#define I2A_PRECISION_SANITIZED 1
#endif
#endif
#ifndef I2A_PRECISION_SANITIZED
#define I2A_PRECISION_SANITIZED 0
#endif

TEST(Registration, SmallObjectUnderNoisePrecision) {
  // Under the sanitizers (10-20x slower) one case each: the code paths, not
  // the statistics, which are then only printed.
  const int n = I2A_PRECISION_SANITIZED ? 1 : 8;
  const Precision plain = small_object_precision(false, n);
  const Precision metric = small_object_precision(true, n);
  if (I2A_PRECISION_SANITIZED || std::getenv("I2A_PRECISION_NOISE") || std::getenv("I2A_PRECISION_SIZE")) return;  // printed only
  EXPECT_LT(plain.mean_deg, 1.0);
  EXPECT_LT(metric.mean_deg, 0.75 * plain.mean_deg) << "the metric normals and plane centres are the more precise polish";
}

// Tightness is measured to the other cloud's surface (issue 10, sixth
// round): a large object sampled more sparsely than the inlier distance,
// registered right, must not be called loose because its points lie
// farther than the inlier distance from the other side's samples.
TEST(Registration, SparselySampledLargeObjectIsNotLoose) {
  testing::CaseOptions o;
  o.first = o.second = {1.0, 0.0, 0.001};
  o.min_size = o.max_size = 0.5;
  const std::vector<Eigen::Vector3d> cloud = testing::synthetic_object(24);
  const testing::RegistrationCase rc = testing::make_case(cloud, 4242, o);
  const testing::Direction d = testing::forward(rc);
  RegistrationOptions opt;
  opt.inlier_distance = 0.005;
  opt.threads = 2;
  Result<RegistrationResult> r = register_clouds(*d.source, *d.target, opt);
  ASSERT_TRUE(r.is_ok()) << r.status().message();
  const RegistrationResult& v = r.value();
  std::printf("50 cm L-shape, %zu + %zu points: %.3f deg, %.2f mm, fit %.2f / %.2f, tightness %.2f, %s\n", d.source->size(), d.target->size(),
              testing::rotation_error_deg(d, v.transform), 1000.0 * testing::centroid_error_m(d, v.transform), v.fitness, v.reverse_fitness,
              v.tightness, verdict_name(v.verdict));
  EXPECT_LT(testing::rotation_error_deg(d, v.transform), 1.0);
  EXPECT_LT(testing::centroid_error_m(d, v.transform), 0.002);
  EXPECT_GE(v.tightness, RegistrationOptions{}.min_tightness);
  EXPECT_LT(v.fitness, 0.9) << "the case is meant to be sampled more sparsely than the inlier distance";
}

TEST(Registration, BitIdenticalForOneAndTwoThreads) {
  const testing::Trial trial = testing::make_trial(testing::synthetic_object(), 3);
  RegistrationOptions one, two;
  one.inlier_distance = two.inlier_distance = 0.004;
  one.threads = 1;
  two.threads = 2;
  Result<RegistrationResult> a = register_clouds(trial.source, trial.target, one);
  Result<RegistrationResult> b = register_clouds(trial.source, trial.target, two);
  ASSERT_TRUE(a.is_ok() && b.is_ok());
  EXPECT_EQ(a.value().transform.matrix(), b.value().transform.matrix());
  EXPECT_EQ(a.value().fitness, b.value().fitness);
  EXPECT_EQ(a.value().rmse, b.value().rmse);
}

// The verdict's polish-spread rule (issue 10, fourth round): polishes from
// distinct starts that met the winner only within more than the limit make
// an otherwise confident estimate doubtful, with the figures in the reason;
// within the limit, or with the rule off, it stays confident.
TEST(Registration, PolishesThatMeetOnlyLooselyMakeTheEstimateDoubtful) {
  RegistrationOptions opt;
  RegistrationResult r;
  r.fitness = r.reverse_fitness = 0.9;
  r.tightness = 0.95;
  r.polish_spread_angle = 0.5 * M_PI / 180.0;
  r.polish_spread_shift = 0.0005;
  judge(opt, &r);
  EXPECT_EQ(r.verdict, RegistrationVerdict::kConfident);
  EXPECT_TRUE(r.reasons.empty());
  r.polish_spread_angle = 1.6 * M_PI / 180.0;
  judge(opt, &r);
  EXPECT_EQ(r.verdict, RegistrationVerdict::kDoubtful);
  ASSERT_EQ(r.reasons.size(), 1u);
  EXPECT_NE(r.reasons[0].find("distinct starts"), std::string::npos) << r.reasons[0];
  EXPECT_NE(r.reasons[0].find("1.60 deg"), std::string::npos) << r.reasons[0];
  r.polish_spread_angle = 0.0;
  r.polish_spread_shift = 0.002;  // beyond the 1.5 mm limit
  judge(opt, &r);
  EXPECT_EQ(r.verdict, RegistrationVerdict::kDoubtful);
  opt.max_polish_spread_deg = 0.0;  // not judged
  judge(opt, &r);
  EXPECT_EQ(r.verdict, RegistrationVerdict::kConfident);
}

TEST(Registration, FailsClearlyWhenNoHypothesisFits) {
  // A ball of points against a thin plate: no rigid motion puts 30 % of the
  // ball within 4 mm of the plate.
  SplitMix64 rng(11);
  std::vector<Eigen::Vector3d> ball, plate;
  for (int i = 0; i < 3000; ++i) {
    Eigen::Vector3d p(rng.normal(), rng.normal(), rng.normal());
    ball.push_back(0.1 * p.normalized() * std::cbrt(rng.uniform()));
    plate.emplace_back(0.3 * rng.uniform(), 0.3 * rng.uniform(), 0.0005 * rng.uniform());
  }
  RegistrationOptions opt;
  opt.inlier_distance = 0.004;
  Result<RegistrationResult> r = register_clouds(ball, plate, opt);
  ASSERT_FALSE(r.is_ok());
  EXPECT_NE(r.status().message().find("no hypothesis fits"), std::string::npos) << r.status().message();
}

TEST(Registration, DegenerateCloudsAreRejected) {
  std::vector<Eigen::Vector3d> line, few(5, Eigen::Vector3d::Zero()), ok = testing::synthetic_object(8);
  for (int i = 0; i < 100; ++i) line.emplace_back(0.01 * i, 0.0, 0.0);
  Result<RegistrationResult> r = register_clouds(line, ok, RegistrationOptions{});
  ASSERT_FALSE(r.is_ok());
  EXPECT_NE(r.status().message().find("lie on a line"), std::string::npos);
  r = register_clouds(ok, few, RegistrationOptions{});
  ASSERT_FALSE(r.is_ok());
  EXPECT_NE(r.status().message().find("need at least 10"), std::string::npos);
  std::vector<Eigen::Vector3d> same(50, Eigen::Vector3d(1, 2, 3));
  r = register_clouds(same, ok, RegistrationOptions{});
  ASSERT_FALSE(r.is_ok());
  EXPECT_NE(r.status().message().find("coincide"), std::string::npos);
}

}  // namespace
}  // namespace i2a::goal
