// The whole engine against golden runs of the official PyTorch code:
//   - the official `small` set (../shared, skipped when absent), exported
//     from its checkpoint with exporter/i2a-export;
//   - the project's own fixtures/tiny sets (in the repository, so a fresh
//     clone is golden-tested too), exported with exporter/tools/export_fixture.py.
// Noise is injected from the recorded draws. Checks the limits: every
// intermediate within 1e-4 relative (max-abs / max-abs of the reference),
// steps_eps within 1e-4 at every step, FPS indices exact, final xyz within
// 1e-4 m, rotation within 1e-3 rad, openness within 1e-4. Prints the maxima.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "runtime/farthest_point_sampling.h"
#include "runtime/input_files.h"
#include "tests/runtime/runtime_test_support.h"

namespace i2a::runtime {
namespace {

using testing::CapturingObserver;
using testing::rel_error;

bool run_command(const std::string& cmd) {
  const int rc = std::system(cmd.c_str());
  return rc == 0;
}

// Intermediates compared against the reference (manifest names).
const char* kIntermediates[] = {
    "rgb_normalized", "backbone_res1_cam0", "backbone_res2_cam0", "backbone_res3_cam0", "backbone_res4_cam0",
    "backbone_res5_cam0", "fpn_res3", "context_feats_pre_vl", "instr_feats", "context", "context_feats",
    "curr_gripper_internal", "gripper_feats", "adaln_gripper_feats", "fps_feats", "fps_pos",
    "goal_anchor_xyz",  // the goal-anchor variant only
    "steps_trajectory_in", "steps_x0_pos", "steps_x0_rot", "steps_prev_pos", "steps_prev_rot",
    "trajectory_final_internal"};

double geodesic_angle(const float* qa, const float* qb) {
  double dot = 0;
  for (int i = 0; i < 4; ++i) dot += static_cast<double>(qa[i]) * static_cast<double>(qb[i]);
  double na = 0, nb = 0;
  for (int i = 0; i < 4; ++i) {
    na += static_cast<double>(qa[i]) * static_cast<double>(qa[i]);
    nb += static_cast<double>(qb[i]) * static_cast<double>(qb[i]);
  }
  const double c = std::min(1.0, std::abs(dot) / std::sqrt(na * nb));
  // 2 acos(c) is ill-conditioned near 1; use the half-angle chord instead.
  const double s = std::sqrt(std::max(0.0, 1.0 - c * c));
  return 2.0 * std::atan2(s, c);
}

struct GoldenMode {
  bool exact_backbone = false;
  bool replay_decisions = false;  // --decisions: the reference's fps_indices
};

// Without replay: every FPS pick that differs from the reference follows a
// first divergent pick whose margin in the reference (its own features,
// context_feats.npy) is below 1e-5 relative. Prints the smallest margins.
void check_fps_margins(const std::string& fixture, const std::vector<double>& got, int64_t B, int64_t count) {
  auto feats = read_npy(fixture + "/context_feats.npy");
  auto want = read_npy(fixture + "/fps_indices.npy");
  ASSERT_TRUE(feats.is_ok() && want.is_ok());
  const int64_t N = feats.value().shape[1], F = feats.value().shape[2];
  std::vector<double> dist(static_cast<size_t>(N)), margins(static_cast<size_t>(count));
  std::vector<int64_t> idx(static_cast<size_t>(count));
  for (int64_t b = 0; b < B; ++b) {
    farthest_point_sample_margins(feats.value().f32() + b * N * F, N, F, count, dist.data(), idx.data(),
                                  margins.data());
    std::vector<double> sorted(margins.begin() + 1, margins.end());
    std::sort(sorted.begin(), sorted.end());
    std::printf("  fps margins (reference, batch %lld): smallest %.3g, %.3g, %.3g\n", static_cast<long long>(b),
                sorted.size() > 0 ? sorted[0] : 0.0, sorted.size() > 1 ? sorted[1] : 0.0,
                sorted.size() > 2 ? sorted[2] : 0.0);
    for (int64_t i = 0; i < count; ++i) {
      if (got[static_cast<size_t>(b * count + i)] == static_cast<double>(want.value().i64()[b * count + i])) continue;
      std::printf("  fps pick %lld differs; reference margin %.3g\n", static_cast<long long>(i),
                  margins[static_cast<size_t>(i)]);
      EXPECT_LT(margins[static_cast<size_t>(i)], 1e-5) << "pick " << i << " flipped with a clear reference margin";
      break;  // later picks follow from this one
    }
  }
}

void check_golden(const std::string& fixture, const std::string& policy, int threads, GoldenMode mode = {}) {
  auto engine = Engine::load(policy);
  ASSERT_TRUE(engine.is_ok()) << engine.status().message();
  auto in = load_input_dir(fixture, engine.value()->config());
  ASSERT_TRUE(in.is_ok()) << in.status().message();
  auto noise = load_noise_dir(fixture);
  ASSERT_TRUE(noise.is_ok()) << noise.status().message();
  const PolicyInputs& inputs = in.value()->inputs;
  const int64_t B = inputs.rgb.dim(0), L = inputs.traj_len;
  EngineOptions options;
  options.threads = threads;
  options.max_batch = B;
  options.max_traj_len = L;
  options.exact_backbone = mode.exact_backbone;
  ASSERT_TRUE(engine.value()->prepare(options).is_ok());
  CapturingObserver obs;
  std::vector<float> out(static_cast<size_t>(B * L * 8));
  NoiseSource source;
  source.injected = &noise.value()->noise;
  std::unique_ptr<LoadedDecisions> decisions;
  if (mode.replay_decisions) {
    auto dec = load_decisions_dir(fixture);
    ASSERT_TRUE(dec.is_ok()) << dec.status().message();
    decisions = std::move(dec.value());
    source.decisions = &decisions->decisions;
  }
  const Status st = engine.value()->infer(inputs, source, out, &obs);
  ASSERT_TRUE(st.is_ok()) << st.message();

  std::printf("golden %s (threads %d, %s backbone%s):\n", fixture.c_str(), threads,
              mode.exact_backbone ? "exact double-accumulation" : "float32 implicit-GEMM",
              mode.replay_decisions ? ", FPS decisions replayed" : "");
  const model_format::PolicyConfig& c = engine.value()->config();
  for (const char* name : kIntermediates) {
    if (!c.use_instruction && std::string(name) == "instr_feats") continue;
    const std::string path = fixture + "/" + name + ".npy";
    if (!std::filesystem::exists(path)) continue;
    auto want = read_npy(path);
    ASSERT_TRUE(want.is_ok()) << want.status().message();
    ASSERT_TRUE(obs.values.count(name)) << "the engine did not report " << name;
    const auto ref = testing::as_f64(want.value());
    ASSERT_EQ(obs.values[name].size(), ref.size()) << name;
    const double err = rel_error(obs.values[name], ref);
    std::printf("  %-26s rel %.3g\n", name, err);
    EXPECT_LT(err, 1e-4) << name;
  }
  // FPS indices: exact.
  {
    auto want = read_npy(fixture + "/fps_indices.npy");
    ASSERT_TRUE(want.is_ok());
    const auto ref = testing::as_f64(want.value());
    int64_t mismatches = 0;
    for (size_t i = 0; i < ref.size(); ++i) mismatches += obs.values["fps_indices"][i] != ref[i];
    std::printf("  %-26s %lld of %zu differ\n", "fps_indices", static_cast<long long>(mismatches), ref.size());
    EXPECT_EQ(mismatches, 0);
    if (!mode.replay_decisions) check_fps_margins(fixture, obs.values["fps_indices"], B, static_cast<int64_t>(ref.size()) / B);
  }
  // steps_eps: within 1e-4 at every step.
  {
    auto want = read_npy(fixture + "/steps_eps.npy");
    ASSERT_TRUE(want.is_ok());
    const auto ref = testing::as_f64(want.value());
    const auto& got = obs.values["steps_eps"];
    const size_t per_step = ref.size() / static_cast<size_t>(want.value().shape[0]);
    double worst = 0;
    for (size_t k = 0; k * per_step < ref.size(); ++k) {
      const std::vector<double> a(got.begin() + static_cast<long>(k * per_step), got.begin() + static_cast<long>((k + 1) * per_step));
      const std::vector<double> b(ref.begin() + static_cast<long>(k * per_step), ref.begin() + static_cast<long>((k + 1) * per_step));
      const double e = rel_error(a, b);
      worst = std::max(worst, e);
      EXPECT_LT(e, 1e-4) << "steps_eps at step " << k;
    }
    std::printf("  %-26s worst step rel %.3g\n", "steps_eps", worst);
  }
  // Final output.
  auto want = read_npy(fixture + "/output_trajectory.npy");
  ASSERT_TRUE(want.is_ok());
  const float* ref = want.value().f32();
  double xyz = 0, rot = 0, open = 0;
  for (int64_t r = 0; r < B * L; ++r) {
    for (int a = 0; a < 3; ++a) xyz = std::max(xyz, std::abs(static_cast<double>(out[static_cast<size_t>(r * 8 + a)] - ref[r * 8 + a])));
    rot = std::max(rot, geodesic_angle(out.data() + r * 8 + 3, ref + r * 8 + 3));
    open = std::max(open, std::abs(static_cast<double>(out[static_cast<size_t>(r * 8 + 7)] - ref[r * 8 + 7])));
  }
  std::printf("  final: xyz %.3g m, rotation %.3g rad, openness %.3g\n", xyz, rot, open);
  EXPECT_LT(xyz, 1e-4);
  EXPECT_LT(rot, 1e-3);
  EXPECT_LT(open, 1e-4);
}

TEST(EngineGolden, OfficialSmallSet) {
  const std::string g = testing::golden_dir();
  if (g.empty()) GTEST_SKIP() << "shared golden data (I2A_SHARED_DIR/fixtures/official/small) is absent";
  const std::string dir = testing::scratch_dir("golden_official_small");
  const std::string policy = dir + "/small.i2a";
  // The golden bounds already include the official 0.04 buffer.
  ASSERT_TRUE(run_command("/usr/bin/python3 '" + testing::source_dir() + "/exporter/i2a-export' '" + g + "/checkpoint.pth' -o '" + policy +
                          "' --bounds '" + g + "/gripper_loc_bounds.npy' --bounds-buffer 0 -q"))
      << "exporter/i2a-export failed on the official checkpoint";
  check_golden(g, policy, 2);
  // The golden numerics with the reference's sampling decisions replayed.
  check_golden(g, policy, 1, GoldenMode{.replay_decisions = true});
  // The exact (double-accumulating) backbone path stays selectable and
  // tested. Its scalar convolutions take minutes under ASan at -O1, so the
  // sanitizer build checks it on the tiny fixtures only (same code path).
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
  std::printf("exact backbone on the official set: skipped in sanitizer builds (covered by the tiny fixtures)\n");
#else
  check_golden(g, policy, 2, GoldenMode{.exact_backbone = true});
#endif
}

class TinyFixture : public ::testing::TestWithParam<const char*> {};

TEST_P(TinyFixture, MatchesTheReference) {
  const std::string fixture = testing::source_dir() + "/fixtures/tiny" + GetParam();
  if (!std::filesystem::exists(fixture + "/manifest.json")) GTEST_SKIP() << "fixture " << fixture << " is absent";
  const std::string name = std::string("golden_tiny") + (GetParam()[0] ? GetParam() + 1 : "");
  const std::string policy = testing::scratch_dir(name) + "/tiny.i2a";
  ASSERT_TRUE(run_command("/usr/bin/python3 '" + testing::source_dir() + "/exporter/tools/export_fixture.py' '" + fixture + "' -o '" + policy + "' -q"))
      << "exporting " << fixture << " failed";
  check_golden(fixture, policy, 1);
  check_golden(fixture, policy, 2);
  check_golden(fixture, policy, 1, GoldenMode{.exact_backbone = true});
  check_golden(fixture, policy, 2, GoldenMode{.replay_decisions = true});
}

INSTANTIATE_TEST_SUITE_P(Fixtures, TinyFixture, ::testing::Values("", "/ncam1", "/diffuser_actor", "/vector_token",
                                                                  "/goal_anchor"));

}  // namespace
}  // namespace i2a::runtime
