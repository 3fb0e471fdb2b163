#include "tests/runtime/runtime_test_support.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <random>

#include "model_format/policy_writer.h"
#include "model_format/synthetic_policy.h"

namespace i2a::runtime::testing {

model_format::PolicyConfig tiny_config(bool imagine2act, bool instruction, uint32_t cameras, uint32_t inference_steps) {
  model_format::PolicyConfig c = model_format::paper_config();
  c.architecture = imagine2act ? model_format::Architecture::kImagine2Act : model_format::Architecture::kDiffuserActor;
  c.embedding_dim = 48;
  c.num_heads = 8;
  c.nhist = 2;
  c.num_cameras = cameras;
  c.image_height = 64;
  c.image_width = 64;
  c.use_instruction = instruction;
  c.instruction_tokens = 5;
  c.instruction_dim = 16;
  c.backbone_layers = {1, 1, 1, 1};
  c.backbone_width = 4;
  c.vl_attention_layers = instruction ? 1 : 0;
  c.lang_attention_layers = instruction ? 1 : 0;
  c.gripper_context_layers = 1;
  c.cross_attn_layers = 1;
  c.self_attn_layers = 1;
  c.rotation_self_attn_layers = 1;
  c.position_self_attn_layers = 1;
  c.bounds_min = {-0.3, -0.5, 0.6};
  c.bounds_max = {0.7, 0.5, 1.6};
  c.bounds_source = "test";
  c.diffusion.inference_steps = inference_steps;
  return c;
}

namespace {
std::string env_or(const char* var, const char* fallback) {
  const char* v = std::getenv(var);
  return v != nullptr && v[0] != '\0' ? v : fallback;
}
}  // namespace

std::string source_dir() { return env_or("I2A_SOURCE_DIR", I2A_DEFAULT_SOURCE_DIR); }
std::string build_dir() { return env_or("I2A_BUILD_DIR", I2A_DEFAULT_BUILD_DIR); }

std::string scratch_dir(const std::string& name) {
  const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string test = info != nullptr ? std::string(info->test_suite_name()) + "." + info->name() : "no_test";
  for (char& ch : test)
    if (ch == '/') ch = '_';
  const std::filesystem::path dir = std::filesystem::path(build_dir()) / "test_scratch" /
                                    test / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

std::string write_tiny_policy(model_format::PolicyConfig config, uint64_t seed, const std::string& name) {
  const std::string path = scratch_dir("policy_" + name) + "/" + name + ".i2a";
  std::vector<model_format::WriterTensor> tensors = model_format::synthesize_tensors(&config, seed);
  const Status st = model_format::write_policy_file(path, config, tensors);
  EXPECT_TRUE(st.is_ok()) << st.message();
  return path;
}

std::unique_ptr<OwnedInputs> make_inputs(const model_format::PolicyConfig& c, int64_t B, int64_t L, uint64_t seed) {
  auto in = std::make_unique<OwnedInputs>();
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  const int64_t ncam = c.num_cameras, hw = static_cast<int64_t>(c.image_height) * c.image_width;
  in->rgb.resize(static_cast<size_t>(B * ncam * 3 * hw));
  for (float& v : in->rgb) v = unit(rng);
  in->pcd.resize(in->rgb.size());
  for (int64_t i = 0; i < B * ncam; ++i)
    for (int64_t a = 0; a < 3; ++a)
      for (int64_t p = 0; p < hw; ++p) {
        const double lo = c.bounds_min[static_cast<size_t>(a)], hi = c.bounds_max[static_cast<size_t>(a)];
        in->pcd[static_cast<size_t>((i * 3 + a) * hw + p)] =
            static_cast<float>(lo + (hi - lo) * (-0.1 + 1.2 * static_cast<double>(unit(rng))));
      }
  in->curr_gripper.resize(static_cast<size_t>(B * c.nhist * 8));
  std::normal_distribution<float> normal(0.0f, 1.0f);
  for (int64_t r = 0; r < B * c.nhist; ++r) {
    float* g = in->curr_gripper.data() + r * 8;
    for (int a = 0; a < 3; ++a) {
      const double lo = c.bounds_min[static_cast<size_t>(a)], hi = c.bounds_max[static_cast<size_t>(a)];
      g[a] = static_cast<float>(lo + (hi - lo) * (0.1 + 0.8 * static_cast<double>(unit(rng))));
    }
    float q[4], n = 0;
    for (float& v : q) {
      v = normal(rng);
      n += v * v;
    }
    for (int k = 0; k < 4; ++k) g[3 + k] = q[k] / std::sqrt(n);
    g[7] = unit(rng) > 0.5f ? 1.0f : 0.0f;
  }
  if (c.use_instruction) {
    in->instruction.resize(static_cast<size_t>(B * c.instruction_tokens * c.instruction_dim));
    for (float& v : in->instruction) v = normal(rng);
  }
  if (c.has_transformation_token()) {
    in->gt_matrix.assign(static_cast<size_t>(B * 16), 0.0f);
    for (int64_t b = 0; b < B; ++b) {
      float* m = in->gt_matrix.data() + b * 16;
      const float a = unit(rng) * 1.0f, ca = std::cos(a), sa = std::sin(a);
      const float r[9] = {ca, -sa, 0, sa, ca, 0, 0, 0, 1};
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) m[i * 4 + j] = r[i * 3 + j];
      for (int i = 0; i < 3; ++i) m[i * 4 + 3] = 0.3f * (unit(rng) - 0.5f);
      m[15] = 1.0f;
    }
  }
  const int64_t H = c.image_height, W = c.image_width;
  in->inputs.rgb = TensorSpan::of(in->rgb, {B, ncam, 3, H, W});
  in->inputs.pcd = TensorSpan::of(in->pcd, {B, ncam, 3, H, W});
  in->inputs.curr_gripper = TensorSpan::of(in->curr_gripper, {B, static_cast<int64_t>(c.nhist), 8});
  if (c.use_instruction)
    in->inputs.instruction = TensorSpan::of(in->instruction, {B, static_cast<int64_t>(c.instruction_tokens),
                                                              static_cast<int64_t>(c.instruction_dim)});
  if (c.has_transformation_token()) in->inputs.gt_matrix = TensorSpan::of(in->gt_matrix, {B, 4, 4});
  in->inputs.traj_len = L;
  return in;
}

std::string golden_dir() {
  const std::string shared = env_or("I2A_SHARED_DIR", I2A_DEFAULT_SHARED_DIR);
  if (shared.empty()) return "";
  const std::string dir = shared + "/fixtures/official/small";
  return std::filesystem::exists(dir + "/manifest.json") ? dir : "";
}

NpyArray load_golden(const std::string& name) {
  auto a = read_npy(golden_dir() + "/" + name + ".npy");
  EXPECT_TRUE(a.is_ok()) << a.status().message();
  return a.is_ok() ? std::move(a.value()) : NpyArray{};
}

std::vector<double> as_f64(const NpyArray& a) {
  std::vector<double> v(static_cast<size_t>(a.num_elements()));
  for (size_t i = 0; i < v.size(); ++i) {
    switch (a.dtype) {
      case NpyDtype::kF32: v[i] = static_cast<double>(a.f32()[i]); break;
      case NpyDtype::kF64: v[i] = a.f64()[i]; break;
      case NpyDtype::kI64: v[i] = static_cast<double>(a.i64()[i]); break;
      default: v[i] = 0; break;
    }
  }
  return v;
}

void CapturingObserver::on_tensor(const TensorEvent& e) {
  const std::string name(e.name);
  auto& v = values[name];
  if (v.empty()) {
    int64_t n = 1;
    for (int64_t d : e.full_shape) n *= d;
    v.assign(static_cast<size_t>(n), 0.0);
    shapes[name].assign(e.full_shape.begin(), e.full_shape.end());
  }
  for (int64_t i = 0; i < e.count; ++i)
    v[static_cast<size_t>(e.offset + i)] = e.f32 != nullptr ? static_cast<double>(e.f32[i]) : static_cast<double>(e.i64[i]);
}

double rel_error(const std::vector<double>& a, const std::vector<double>& b) {
  double num = 0, den = 0;
  for (size_t i = 0; i < a.size() && i < b.size(); ++i) {
    num = std::max(num, std::abs(a[i] - b[i]));
    den = std::max(den, std::abs(b[i]));
  }
  return den > 0 ? num / den : num;
}

}  // namespace i2a::runtime::testing
