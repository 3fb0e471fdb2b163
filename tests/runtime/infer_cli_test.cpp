// The `i2a infer` contract: output_trajectory.npy (B, L, 8), --dump writes
// the manifest's intermediates, --threads 1 and 2 give identical files,
// --noise replays injected draws, and bad input exits non-zero with a one-line
// message naming the file and the problem.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "kernels/dispatch.h"
#include "runtime/philox_normal.h"
#include "tests/runtime/runtime_test_support.h"

namespace i2a::runtime {
namespace {

namespace fs = std::filesystem;
using testing::make_inputs;
using testing::scratch_dir;
using testing::tiny_config;
using testing::write_tiny_policy;

std::string i2a_binary() { return testing::build_dir() + "/bin/i2a"; }

std::string read_file(const std::string& path) {
  std::string out;
  if (FILE* f = std::fopen(path.c_str(), "rb")) {
    char buf[65536];
    size_t n;
    while ((n = std::fread(buf, 1, sizeof(buf), f)) > 0) out.append(buf, n);
    std::fclose(f);
  }
  return out;
}

struct CliResult {
  int code;
  std::string err;
};

CliResult run_cli(const std::string& args, const std::string& dir) {
  const std::string err_file = dir + "/stderr.txt";
  const int rc = std::system((i2a_binary() + " " + args + " 2> '" + err_file + "'").c_str());
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, read_file(err_file)};
}

class InferCli : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(i2a_binary())) GTEST_SKIP() << "i2a binary not built at " << i2a_binary();
    dir_ = scratch_dir("infer_cli");
    config_ = tiny_config(true, true, 2, 10);
    policy_ = write_tiny_policy(config_, 4, "infer_cli");
    inputs_dir_ = dir_ + "/inputs";
    fs::create_directories(inputs_dir_);
    auto in = make_inputs(config_, 2, 3, 9);
    const int64_t ncam = 2, H = 64, W = 64;
    ASSERT_TRUE(write_npy(inputs_dir_ + "/rgb_obs.npy", NpyDtype::kF32, {2, ncam, 3, H, W}, in->rgb.data()).is_ok());
    ASSERT_TRUE(write_npy(inputs_dir_ + "/pcd_obs.npy", NpyDtype::kF32, {2, ncam, 3, H, W}, in->pcd.data()).is_ok());
    ASSERT_TRUE(write_npy(inputs_dir_ + "/instruction.npy", NpyDtype::kF32, {2, 5, 16}, in->instruction.data()).is_ok());
    ASSERT_TRUE(write_npy(inputs_dir_ + "/curr_gripper.npy", NpyDtype::kF32, {2, 2, 8}, in->curr_gripper.data()).is_ok());
    ASSERT_TRUE(write_npy(inputs_dir_ + "/gt_matrix.npy", NpyDtype::kF32, {2, 4, 4}, in->gt_matrix.data()).is_ok());
    const uint8_t mask[6] = {0, 0, 0, 0, 0, 0};
    ASSERT_TRUE(write_npy(inputs_dir_ + "/trajectory_mask.npy", NpyDtype::kBool, {2, 3}, mask).is_ok());
  }
  std::string copy_inputs(const std::string& name) {
    const std::string d = dir_ + "/" + name;
    fs::create_directories(d);
    for (const auto& e : fs::directory_iterator(inputs_dir_)) fs::copy_file(e.path(), d + "/" + e.path().filename().string(), fs::copy_options::overwrite_existing);
    return d;
  }
  std::string dir_, policy_, inputs_dir_;
  model_format::PolicyConfig config_;
};

TEST_F(InferCli, WritesTheTrajectoryAndDumps) {
  const std::string out1 = dir_ + "/out1", out2 = dir_ + "/out2";
  auto r = run_cli("infer --policy '" + policy_ + "' --inputs '" + inputs_dir_ + "' --out '" + out1 + "' --seed 3 --threads 1 --dump", dir_);
  ASSERT_EQ(r.code, 0) << r.err;
  auto traj = read_npy(out1 + "/output_trajectory.npy");
  ASSERT_TRUE(traj.is_ok());
  EXPECT_EQ(traj.value().shape, (std::vector<int64_t>{2, 3, 8}));
  for (const char* name : {"context_feats", "fps_indices", "adaln_gripper_feats", "steps_eps", "steps_prev_pos",
                           "steps_prev_rot", "steps_x0_pos", "steps_trajectory_in", "steps_timestep", "fpn_res3",
                           "backbone_res5_cam0", "trajectory_final_internal", "context", "instr_feats"}) {
    EXPECT_TRUE(fs::exists(out1 + "/" + name + ".npy")) << name;
  }
  auto eps = read_npy(out1 + "/steps_eps.npy");
  ASSERT_TRUE(eps.is_ok());
  EXPECT_EQ(eps.value().shape, (std::vector<int64_t>{10, 2, 3, 10}));
  auto idx = read_npy(out1 + "/fps_indices.npy");
  ASSERT_TRUE(idx.is_ok());
  EXPECT_EQ(idx.value().dtype, NpyDtype::kI64);

  r = run_cli("infer --policy '" + policy_ + "' --inputs '" + inputs_dir_ + "' --out '" + out2 + "' --seed 3 --threads 2", dir_);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(read_file(out1 + "/output_trajectory.npy"), read_file(out2 + "/output_trajectory.npy"));
  EXPECT_FALSE(fs::exists(out2 + "/steps_eps.npy")) << "intermediates only with --dump";
}

TEST_F(InferCli, NoiseDirectoryReplaysTheSeededStream) {
  // Write the seed-5 stream as noise files: the replay must match --seed 5.
  const std::string noise = dir_ + "/noise";
  fs::create_directories(noise);
  const int64_t B = 2, L = 3, K = 9;
  std::vector<float> init(B * L * 9), pos(K * B * L * 3), rot(K * B * L * 6);
  for (int64_t b = 0; b < B; ++b) {
    fill_normals(5, 0, static_cast<uint32_t>(b), init.data() + b * L * 9, L * 9);
    for (int64_t k = 0; k < K; ++k) {
      fill_normals(5, static_cast<uint32_t>(2 * k + 1), static_cast<uint32_t>(b), pos.data() + (k * B + b) * L * 3, L * 3);
      fill_normals(5, static_cast<uint32_t>(2 * k + 2), static_cast<uint32_t>(b), rot.data() + (k * B + b) * L * 6, L * 6);
    }
  }
  ASSERT_TRUE(write_npy(noise + "/noise_init.npy", NpyDtype::kF32, {B, L, 9}, init.data()).is_ok());
  ASSERT_TRUE(write_npy(noise + "/noise_pos_steps.npy", NpyDtype::kF32, {K, B, L, 3}, pos.data()).is_ok());
  ASSERT_TRUE(write_npy(noise + "/noise_rot_steps.npy", NpyDtype::kF32, {K, B, L, 6}, rot.data()).is_ok());
  auto a = run_cli("infer --policy '" + policy_ + "' --inputs '" + inputs_dir_ + "' --out '" + dir_ + "/seeded' --seed 5", dir_);
  auto b = run_cli("infer --policy '" + policy_ + "' --inputs '" + inputs_dir_ + "' --out '" + dir_ + "/replayed' --noise '" + noise + "'", dir_);
  ASSERT_EQ(a.code, 0) << a.err;
  ASSERT_EQ(b.code, 0) << b.err;
  EXPECT_EQ(read_file(dir_ + "/seeded/output_trajectory.npy"), read_file(dir_ + "/replayed/output_trajectory.npy"));
}

// --decisions replays fps_indices: the dump's own picks change no byte of
// the output; a wrong dtype or an index out of range exits 1 naming it.
TEST_F(InferCli, DecisionsDirectoryReplaysFpsIndices) {
  const std::string own = dir_ + "/own";
  auto a = run_cli("infer --policy '" + policy_ + "' --inputs '" + inputs_dir_ + "' --out '" + own + "' --seed 2 --dump", dir_);
  ASSERT_EQ(a.code, 0) << a.err;
  auto b = run_cli("infer --policy '" + policy_ + "' --inputs '" + inputs_dir_ + "' --out '" + dir_ +
                       "/replayed_fps' --seed 2 --decisions '" + own + "'",
                   dir_);
  ASSERT_EQ(b.code, 0) << b.err;
  EXPECT_EQ(read_file(own + "/output_trajectory.npy"), read_file(dir_ + "/replayed_fps/output_trajectory.npy"));
  auto idx = read_npy(own + "/fps_indices.npy");
  ASSERT_TRUE(idx.is_ok());
  const std::string bad = dir_ + "/bad_decisions";
  fs::create_directories(bad);
  std::vector<float> as_float(idx.value().shape[0] * idx.value().shape[1], 0.0f);
  ASSERT_TRUE(write_npy(bad + "/fps_indices.npy", NpyDtype::kF32, idx.value().shape, as_float.data()).is_ok());
  auto c = run_cli("infer --policy '" + policy_ + "' --inputs '" + inputs_dir_ + "' --out '" + dir_ + "/bad1' --decisions '" + bad + "'", dir_);
  EXPECT_EQ(c.code, 1);
  EXPECT_NE(c.err.find("fps_indices.npy"), std::string::npos) << c.err;
  EXPECT_NE(c.err.find("int64"), std::string::npos) << c.err;
  std::vector<int64_t> out_of_range(as_float.size(), 0);
  out_of_range[1] = 99999;
  ASSERT_TRUE(write_npy(bad + "/fps_indices.npy", NpyDtype::kI64, idx.value().shape, out_of_range.data()).is_ok());
  auto d = run_cli("infer --policy '" + policy_ + "' --inputs '" + inputs_dir_ + "' --out '" + dir_ + "/bad2' --decisions '" + bad + "'", dir_);
  EXPECT_EQ(d.code, 1);
  EXPECT_NE(d.err.find("fps_indices"), std::string::npos) << d.err;
  EXPECT_FALSE(fs::exists(dir_ + "/bad2/output_trajectory.npy"));
}

TEST_F(InferCli, BadInputExitsNonZeroNamingFileAndProblem) {
  struct Case {
    const char* name;
    std::function<void(const std::string&)> damage;
    std::vector<const char*> fragments;
  };
  const std::vector<Case> cases = {
      {"missing", [](const std::string& d) { fs::remove(d + "/pcd_obs.npy"); }, {"pcd_obs.npy", "missing"}},
      {"dtype",
       [](const std::string& d) {
         std::vector<double> g(32, 0.5);
         ASSERT_TRUE(write_npy(d + "/curr_gripper.npy", NpyDtype::kF64, {2, 2, 8}, g.data()).is_ok());
       },
       {"curr_gripper.npy", "float32", "<f8"}},
      {"shape",
       [](const std::string& d) {
         std::vector<float> g(48, 0.5f);
         ASSERT_TRUE(write_npy(d + "/gt_matrix.npy", NpyDtype::kF32, {3, 4, 4}, g.data()).is_ok());
       },
       {"gt_matrix", "expected shape (2, 4, 4)", "got (3, 4, 4)"}},
      {"nan",
       [](const std::string& d) {
         auto a = read_npy(d + "/rgb_obs.npy");
         std::vector<float> v(a.value().f32(), a.value().f32() + a.value().num_elements());
         v[10] = std::nanf("");
         ASSERT_TRUE(write_npy(d + "/rgb_obs.npy", NpyDtype::kF32, a.value().shape, v.data()).is_ok());
       },
       {"rgb_obs", "NaN"}},
      {"bounds",
       [](const std::string& d) {
         auto a = read_npy(d + "/curr_gripper.npy");
         std::vector<float> v(a.value().f32(), a.value().f32() + a.value().num_elements());
         v[0] = -5.0f;
         ASSERT_TRUE(write_npy(d + "/curr_gripper.npy", NpyDtype::kF32, a.value().shape, v.data()).is_ok());
       },
       {"curr_gripper", "outside the workspace bounds"}},
      {"truncated",
       [](const std::string& d) {
         const std::string bytes = read_file(d + "/instruction.npy");
         std::ofstream(d + "/instruction.npy", std::ios::binary) << bytes.substr(0, bytes.size() / 2);
       },
       {"instruction"}},
      {"mask",
       [](const std::string& d) {
         std::vector<float> m(6, 0.0f);
         ASSERT_TRUE(write_npy(d + "/trajectory_mask.npy", NpyDtype::kF32, {2, 3}, m.data()).is_ok());
       },
       {"trajectory_mask.npy", "bool"}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string d = copy_inputs(std::string("bad_") + c.name);
    c.damage(d);
    const std::string out = dir_ + "/out_bad_" + c.name;
    auto r = run_cli("infer --policy '" + policy_ + "' --inputs '" + d + "' --out '" + out + "'", dir_);
    EXPECT_EQ(r.code, 1) << r.err;
    for (const char* f : c.fragments) EXPECT_NE(r.err.find(f), std::string::npos) << "'" << f << "' not in: " << r.err;
    EXPECT_FALSE(fs::exists(out + "/output_trajectory.npy")) << "no output on error";
  }
  auto r = run_cli("infer --policy '" + dir_ + "/nope.i2a' --inputs '" + inputs_dir_ + "' --out '" + dir_ + "/o'", dir_);
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("nope.i2a"), std::string::npos) << r.err;
  r = run_cli("infer --policy '" + policy_ + "' --inputs '" + inputs_dir_ + "' --out '" + dir_ + "/o' --threads 3", dir_);
  EXPECT_EQ(r.code, 2) << r.err;
  r = run_cli("infer --inputs x", dir_);
  EXPECT_EQ(r.code, 2);
}

// The opt-in modes on the command line: ddim:N runs N steps (its dumps say
// so) and gives another trajectory; bad modes are refused by name.
TEST_F(InferCli, OptInModesRunOrAreRefusedByName) {
  const std::string base = "infer --policy '" + policy_ + "' --inputs '" + inputs_dir_ + "' --seed 3 --out '" + dir_;
  auto r = run_cli(base + "/default'", dir_);
  ASSERT_EQ(r.code, 0) << r.err;
  r = run_cli(base + "/ddim' --sampler ddim:5 --dump", dir_);
  ASSERT_EQ(r.code, 0) << r.err;
  auto eps = read_npy(dir_ + "/ddim/steps_eps.npy");
  ASSERT_TRUE(eps.is_ok());
  EXPECT_EQ(eps.value().shape, (std::vector<int64_t>{5, 2, 3, 10}));
  EXPECT_NE(read_file(dir_ + "/default/output_trajectory.npy"), read_file(dir_ + "/ddim/output_trajectory.npy"));
  r = run_cli(base + "/ddpm' --sampler ddpm --precision fp32", dir_);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(read_file(dir_ + "/default/output_trajectory.npy"), read_file(dir_ + "/ddpm/output_trajectory.npy"));

  r = run_cli(base + "/bad' --sampler ddim:7", dir_);
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("sampler ddim: steps 7 must be in 1..100 and divide"), std::string::npos) << r.err;
  r = run_cli(base + "/bad' --sampler ddim:0", dir_);
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("steps 0"), std::string::npos) << r.err;
  r = run_cli(base + "/bad' --sampler fast", dir_);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("sampler 'fast': expected ddpm or ddim:N"), std::string::npos) << r.err;
  r = run_cli(base + "/bad' --precision fp16", dir_);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("precision 'fp16': expected fp32, bf16 or bf16-avx512"), std::string::npos) << r.err;
  // bf16 runs where the CPU has avx512_bf16 and is refused by name elsewhere;
  // I2A_ISA=avx2 forces a kernel table without it.
  ASSERT_TRUE(kernels::init_kernels().is_ok());
  r = run_cli(base + "/bf16' --precision bf16", dir_);
  if (kernels::kernel_table().gemm_packed_bf16.fn != nullptr) {
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(read_file(dir_ + "/default/output_trajectory.npy"), read_file(dir_ + "/bf16/output_trajectory.npy"));
  } else {
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find("precision bf16: needs AVX512-BF16"), std::string::npos) << r.err;
  }
  if (kernels::isa_supported(kernels::Isa::kAvx2)) {
    const char* was = std::getenv("I2A_ISA");
    const std::string saved = was != nullptr ? was : "";
    setenv("I2A_ISA", "avx2", 1);
    r = run_cli(base + "/avx2' --precision bf16", dir_);
    if (was != nullptr) {
      setenv("I2A_ISA", saved.c_str(), 1);
    } else {
      unsetenv("I2A_ISA");
    }
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find("precision bf16: needs AVX512-BF16"), std::string::npos) << r.err;
  }
}

}  // namespace
}  // namespace i2a::runtime
