// The robustness matrix of issue 10: seeded cases over every shared
// reconstructed cloud (imagined/*/pcd.ply) and a synthetic one, for each
// factor (partial views, clutter on either or both sides, sizes 5-50 cm,
// motions up to 180 deg and 30 cm), each registered in both directions.
// Every trial is one of
//   correct - confident and within 1 deg and 2 mm,
//   flagged - ambiguous, doubtful or refused ("no hypothesis fits"),
//   wrong   - confident and outside 1 deg or 2 mm (must never happen).
// The issue asks for >= 95 % correct and 0 wrong; both are printed as
// measured (the first is not met: docs/goal.md). Asserted on the full
// matrix: no trial confident and wrong, the directions agree (correct
// trials within 15 % of a direction's trials of each other), >= 54 %
// correct; always: every flag with its reason. I2A_MATRIX_CSV=1 prints
// one line of figures per trial (for investigating the verdict).
// The matrix (factor x direction) is printed.
//
// Size: 2 trials per factor, direction and cloud (320 registrations of
// clouds capped at 12k points per side, about 60 s of CPU in Release on 2
// threads).
// Under the sanitizers (10-20x slower) only the synthetic cloud runs, one
// trial per cell: the memory checks need the code paths, not the
// statistics.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <cmath>
#include <map>
#include <string>

#include "goal/ply_io.h"
#include "goal/registration.h"
#include "tests/goal/goal_test_util.h"
#include "tests/goal/registration_matrix.h"
#include "tests/goal/registration_trials.h"

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define I2A_MATRIX_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(undefined_behavior_sanitizer)
#define I2A_MATRIX_SANITIZED 1
#endif
#endif
#ifndef I2A_MATRIX_SANITIZED
#define I2A_MATRIX_SANITIZED 0
#endif

namespace i2a::goal {
namespace {

struct Cell {
  int correct = 0, flagged = 0, wrong = 0, flagged_but_right = 0;
  int total() const { return correct + flagged + wrong; }
};

struct NamedCloud {
  std::string name;
  std::vector<Eigen::Vector3d> points;
};

std::vector<NamedCloud> clouds() {
  std::vector<NamedCloud> out;
  const std::string dir = testing::rlbench_dir();
  if (!dir.empty() && !I2A_MATRIX_SANITIZED) {
    for (const testing::RlbenchTask& task : testing::rlbench_tasks()) {
      Result<PointCloud> c = read_ply(dir + "/imagined/" + task.task + "/pcd.ply");
      if (c.is_ok()) out.push_back({task.task, c.value().points});
    }
  }
  out.push_back({"synthetic L-shape", testing::synthetic_object()});
  return out;
}

TEST(RegistrationMatrix, BothDirectionsEveryFactorConfidentOnlyWhenRight) {
  const std::vector<NamedCloud> all = clouds();
  if (testing::rlbench_dir().empty()) std::printf("shared RLBench data not found (I2A_SHARED_DIR): the synthetic cloud only\n");
  const std::vector<testing::Factor> factors = testing::matrix_factors();
  // I2A_MATRIX_TRIALS (trials per cell) and I2A_MATRIX_FACTOR (one row's
  // index) are for investigating; the defaults are what the suite runs.
  int trials = I2A_MATRIX_SANITIZED ? 1 : 2;
  if (const char* e = std::getenv("I2A_MATRIX_TRIALS")) trials = std::max(1, std::atoi(e));
  // I2A_MATRIX_SEED_BASE draws other cases (a check that the thresholds
  // were not fitted to the default seeds).
  uint64_t seed_base = 100000;
  if (const char* e = std::getenv("I2A_MATRIX_SEED_BASE")) seed_base = std::strtoull(e, nullptr, 10);
  int only_factor = -1;
  if (const char* e = std::getenv("I2A_MATRIX_FACTOR")) only_factor = std::atoi(e);
  // I2A_MATRIX_SPARSE_REFINE_ABOVE lowers the size above which the
  // refinements search every second target point below the matrix's cloud
  // sizes (about 8-10k points a side; the default leaves them whole), so
  // that the halving a dense target gets is checked on these cases
  // (docs/goal.md, fifth round).
  size_t sparse_refine_above = RegistrationOptions{}.sparse_refine_above;
  if (const char* e = std::getenv("I2A_MATRIX_SPARSE_REFINE_ABOVE")) sparse_refine_above = std::strtoull(e, nullptr, 10);
  std::map<std::string, Cell> by_cloud;
  std::vector<Cell> cells(factors.size() * 2);
  std::map<std::string, int> reasons;
  Cell sum;
  int unexplained_flags = 0;
  struct Figures {
    double min_tight = 1.0, max_tight = 0.0, max_runner = 0.0, min_fit = 1.0;
  } right_figs, wrong_figs;
  for (size_t f = 0; f < factors.size(); ++f) {
    if (only_factor >= 0 && static_cast<size_t>(only_factor) != f) continue;
    for (size_t c = 0; c < all.size(); ++c) {
      for (int k = 0; k < trials; ++k) {
        const uint64_t seed = seed_base + 1000 * f + 100 * c + static_cast<uint64_t>(k);
        const testing::RegistrationCase rc = testing::make_case(all[c].points, seed, factors[f].options);
        for (int dir = 0; dir < 2; ++dir) {
          const testing::Direction d = dir == 0 ? testing::forward(rc) : testing::backward(rc);
          RegistrationOptions opt;
          opt.inlier_distance = std::max(0.004, rc.size / 100.0);
          opt.threads = 2;
          opt.sparse_refine_above = sparse_refine_above;
          Result<RegistrationResult> r = register_clouds(*d.source, *d.target, opt);
          double ea = 180.0, et = 1.0;
          bool confident = false;
          std::string why;
          if (r.is_ok()) {
            ea = testing::rotation_error_deg(d, r.value().transform);
            et = testing::centroid_error_m(d, r.value().transform);
            confident = r.value().verdict == RegistrationVerdict::kConfident;
            const RegistrationResult& v = r.value();
            char fig[200];
            std::snprintf(fig, sizeof fig, "fit %.2f / %.2f, tightness %.2f, runner-up %.2f at %.0f deg: ", v.fitness, v.reverse_fitness, v.tightness,
                          v.runner_up_fitness, v.runner_up_angle * 180.0 / M_PI);
            why = std::string(fig) + verdict_name(v.verdict);
            const bool near_truth = ea < 1.0 && et < 0.002;
            Figures& fg = near_truth ? right_figs : wrong_figs;
            fg.min_tight = std::min(fg.min_tight, v.tightness);
            fg.max_tight = std::max(fg.max_tight, v.tightness);
            fg.max_runner = std::max(fg.max_runner, v.runner_up_fitness);
            fg.min_fit = std::min(fg.min_fit, std::max(v.fitness, v.reverse_fitness));
            for (const std::string& s : r.value().reasons) why += "; " + s;
            if (!confident && r.value().reasons.empty()) ++unexplained_flags;
            if (!confident) ++reasons[verdict_name(r.value().verdict)];
          } else {
            why = r.status().message();
            ++reasons["refused"];
          }
          const bool right = ea < 1.0 && et < 0.002;
          // CSV columns: factor, cloud, trial, direction, right, size (m),
          // rotation error (deg), centroid error (mm), fitness, reverse
          // fitness, tightness, runner-up rank, rank of the alternative
          // within 5 deg of the truth (-1: none), runner-up angle (deg),
          // both-ways gap (deg, mm), verdict (0 confident, 1 ambiguous,
          // 2 doubtful), polish spread (deg, mm).
          if (std::getenv("I2A_MATRIX_CSV") && r.is_ok()) {
            const RegistrationResult& v = r.value();
            double truth_alt = -1.0;
            for (const auto& a : v.alternatives) {
              if (testing::rotation_error_deg(d, a.transform) < 5.0) { truth_alt = a.relative_rank; break; }
            }
            std::printf("CSV %zu %zu %d %d %d %.3f %.2f %.2f %.3f %.3f %.3f %.3f %.3f %.1f %.3f %.3f %d %.3f %.3f\n", f, c, k, dir, right ? 1 : 0, rc.size, ea, 1000 * et, v.fitness,
                        v.reverse_fitness, v.tightness, v.runner_up_fitness, truth_alt, v.runner_up_angle * 180.0 / M_PI, v.both_ways_angle * 180.0 / M_PI,
                        1000.0 * v.both_ways_shift, static_cast<int>(v.verdict), v.polish_spread_angle * 180.0 / M_PI, 1000.0 * v.polish_spread_shift);
          }
          Cell& cell = cells[2 * f + static_cast<size_t>(dir)];
          Cell& cl = by_cloud[all[c].name];
          if (confident && right) {
            ++cell.correct, ++cl.correct, ++sum.correct;
          } else if (!confident) {
            ++cell.flagged, ++cl.flagged, ++sum.flagged;
            if (right) ++cell.flagged_but_right, ++cl.flagged_but_right, ++sum.flagged_but_right;
          } else {
            ++cell.wrong, ++cl.wrong, ++sum.wrong;
          }
          if (!(confident && right)) {
            std::printf("  %s: %s, %s, seed %llu, size %.0f cm, %s: rotation error %.2f deg, centroid error %.1f mm: %s\n",
                        confident ? "WRONG" : "flagged", factors[f].name.c_str(), all[c].name.c_str(), static_cast<unsigned long long>(seed),
                        100.0 * rc.size, dir == 0 ? "factor in source" : "factor in target", ea, 1000.0 * et, why.c_str());
          }
        }
      }
    }
  }
  std::printf("\n%-32s | %-26s | %-26s\n", "factor (correct/flagged/wrong)", "factor in the source", "factor in the target");
  for (size_t f = 0; f < factors.size(); ++f) {
    const Cell& a = cells[2 * f];
    const Cell& b = cells[2 * f + 1];
    std::printf("%-32s | %3d / %3d / %3d (%2d right) | %3d / %3d / %3d (%2d right)\n", factors[f].name.c_str(), a.correct, a.flagged, a.wrong,
                a.flagged_but_right, b.correct, b.flagged, b.wrong, b.flagged_but_right);
  }
  for (const auto& [name, cl] : by_cloud) {
    std::printf("  cloud %-30s %3d / %3d / %3d\n", name.c_str(), cl.correct, cl.flagged, cl.wrong);
  }
  std::printf("  estimates within 1 deg & 2 mm: tightness %.2f-%.2f, runner-up up to %.2f, best side's fit from %.2f\n", right_figs.min_tight,
              right_figs.max_tight, right_figs.max_runner, right_figs.min_fit);
  std::printf("  estimates outside:            tightness %.2f-%.2f, runner-up up to %.2f, best side's fit from %.2f\n", wrong_figs.min_tight,
              wrong_figs.max_tight, wrong_figs.max_runner, wrong_figs.min_fit);
  for (const auto& [name, n] : reasons) std::printf("  flags: %s %d\n", name.c_str(), n);
  std::printf("all: %d trials, %d correct (%.1f %%), %d flagged (%d of them right), %d wrong\n", sum.total(), sum.correct,
              100.0 * sum.correct / std::max(1, sum.total()), sum.flagged, sum.flagged_but_right, sum.wrong);
  // The criteria, printed as measured: they are not met yet (see
  // docs/goal.md, "Robustness matrix"), so the test guards what is: the
  // two directions behave alike (the defect of issue 10), a floor under
  // the correct share, a ceiling over the confident-and-wrong share, and a
  // reason for every flag.
  const int n = std::max(1, sum.total());
  std::printf("issue 10 criteria: >= 95 %% correct: %s (%.1f %%); 0 confident and wrong: %s (%d)\n", sum.correct >= std::ceil(0.95 * n) ? "met" : "NOT MET",
              100.0 * sum.correct / n, sum.wrong == 0 ? "met" : "NOT MET", sum.wrong);
  // Direction symmetry over the whole matrix: before the fix (one-sided
  // search) the directions were 91 and 51 correct of 160, with 36 and 125
  // confident and wrong.
  int correct_dir[2] = {0, 0}, wrong_dir[2] = {0, 0};
  for (size_t f = 0; f < factors.size(); ++f) {
    for (int k = 0; k < 2; ++k) {
      correct_dir[k] += cells[2 * f + static_cast<size_t>(k)].correct;
      wrong_dir[k] += cells[2 * f + static_cast<size_t>(k)].wrong;
    }
  }
  const int per_direction = n / 2;
  std::printf("correct with the factor in the source / in the target: %d / %d of %d; confident and wrong: %d / %d\n", correct_dir[0], correct_dir[1],
              per_direction, wrong_dir[0], wrong_dir[1]);
  // The floors hold for the full matrix (all eight clouds, 2 cases per
  // cell); a synthetic-only run (no shared data, or the sanitizers) or a
  // narrowed one is too small a sample for them and only prints.
  const bool full = !testing::rlbench_dir().empty() && !I2A_MATRIX_SANITIZED && only_factor < 0 && trials >= 2 && seed_base == 100000;
  if (!full) std::printf("partial matrix (synthetic only or narrowed): the floors below are not asserted\n");
  if (full) {
    EXPECT_LE(std::abs(correct_dir[0] - correct_dir[1]), static_cast<int>(0.15 * per_direction) + 1)
        << "registration must not depend on which cloud is the partial or cluttered one";
    // Measured (issue 10, sixth round: tightness to the other cloud's
    // surface): 174 correct, 146 flagged, 0 wrong; seed base 500000 (not
    // asserted): 177 / 143 / 0 (fourth round: 147 / 173 / 0 and 138 / 182 / 0).
    EXPECT_EQ(sum.wrong, 0) << "an estimate reported as confident must be within 1 deg and 2 mm";
    EXPECT_GE(sum.correct, static_cast<int>(0.54 * n));
  }
  EXPECT_EQ(unexplained_flags, 0) << "every ambiguous or doubtful verdict must say why";
}

}  // namespace
}  // namespace i2a::goal
