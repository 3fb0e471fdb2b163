// Bad input gives a clear error naming the input and the problem, computes
// nothing and writes nothing: missing input, wrong shape, NaN / Inf, gripper
// history outside the workspace, zero quaternion, batch / length beyond the
// prepared limits, policy/input mismatch (cameras, instruction size), bad
// injected noise, unprepared engine, wrong output size.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "tests/runtime/runtime_test_support.h"

namespace i2a::runtime {
namespace {

using testing::make_inputs;
using testing::tiny_config;
using testing::write_tiny_policy;

class BadInput : public ::testing::Test {
 protected:
  void SetUp() override {
    config_ = tiny_config(true, true, 2, 5);
    path_ = write_tiny_policy(config_, 3, "bad_input");
    auto e = Engine::load(path_);
    ASSERT_TRUE(e.is_ok());
    engine_ = std::move(e.value());
    EngineOptions o;
    o.max_batch = 2;
    o.max_traj_len = 2;
    ASSERT_TRUE(engine_->prepare(o).is_ok());
    inputs_ = make_inputs(config_, 1, 2, 8);
  }
  // Runs infer and expects an error containing every fragment; the output
  // must stay untouched.
  void expect_error(const PolicyInputs& in, std::initializer_list<const char*> fragments, const NoiseSource& noise = {},
                    size_t out_size = 16) {
    std::vector<float> out(out_size, 123.0f);
    const Status st = engine_->infer(in, noise, out);
    ASSERT_FALSE(st.is_ok());
    for (const char* f : fragments) EXPECT_NE(st.message().find(f), std::string::npos) << "'" << f << "' not in: " << st.message();
    for (float v : out) ASSERT_EQ(v, 123.0f) << "output written on error";
  }
  model_format::PolicyConfig config_;
  std::string path_;
  std::unique_ptr<Engine> engine_;
  std::unique_ptr<testing::OwnedInputs> inputs_;
};

TEST_F(BadInput, ValidInputsPass) {
  std::vector<float> out(16);
  EXPECT_TRUE(engine_->infer(inputs_->inputs, {}, out).is_ok());
}

TEST_F(BadInput, MissingInputs) {
  PolicyInputs in = inputs_->inputs;
  in.instruction = {};
  expect_error(in, {"instruction", "missing"});
  in = inputs_->inputs;
  in.gt_matrix = {};
  expect_error(in, {"gt_matrix", "missing"});
  in = inputs_->inputs;
  in.pcd = {};
  expect_error(in, {"pcd_obs", "missing"});
}

TEST_F(BadInput, WrongShapesNameExpectedAndActual) {
  PolicyInputs in = inputs_->inputs;
  in.rgb = TensorSpan::of(inputs_->rgb, {1, 2, 3, 32, 128});
  expect_error(in, {"rgb_obs", "expected shape (1, 2, 3, 64, 64)", "got (1, 2, 3, 32, 128)"});
  in = inputs_->inputs;
  in.curr_gripper = TensorSpan::of(std::span<const float>(inputs_->curr_gripper).subspan(0, 9), {1, 3, 3});
  expect_error(in, {"curr_gripper", "expected shape (1, 2, 8)"});
  in = inputs_->inputs;
  in.rgb.data = in.rgb.data.subspan(0, 100);  // shape says more than the data holds
  expect_error(in, {"rgb_obs", "needs"});
}

TEST_F(BadInput, PolicyInputMismatch) {
  // A one-camera input for a two-camera policy.
  const auto one_cam = tiny_config(true, true, 1, 5);
  auto in1 = make_inputs(one_cam, 1, 2, 8);
  PolicyInputs in = in1->inputs;
  expect_error(in, {"rgb_obs", "(1, 2, 3, 64, 64)", "got (1, 1, 3, 64, 64)"});
  // Instruction features of the wrong size (e.g. another text encoder).
  in = inputs_->inputs;
  in.instruction = TensorSpan::of(std::span<const float>(inputs_->instruction).subspan(0, 5 * 8), {1, 5, 8});
  expect_error(in, {"instruction", "(1, 5, 16)", "got (1, 5, 8)"});
}

TEST_F(BadInput, NanAndInfNameTheElement) {
  auto in = make_inputs(config_, 1, 2, 8);
  in->pcd[77] = std::numeric_limits<float>::quiet_NaN();
  expect_error(in->inputs, {"pcd_obs", "element 77", "NaN"});
  in = make_inputs(config_, 1, 2, 8);
  in->gt_matrix[3] = std::numeric_limits<float>::infinity();
  expect_error(in->inputs, {"gt_matrix", "element 3", "infinite"});
  in = make_inputs(config_, 1, 2, 8);
  in->instruction[5] = -std::numeric_limits<float>::infinity();
  expect_error(in->inputs, {"instruction", "infinite"});
}

TEST_F(BadInput, GripperOutsideTheWorkspace) {
  auto in = make_inputs(config_, 1, 2, 8);
  in->curr_gripper[8 + 2] = 3.0f;  // history 1, z far above the workspace (max 1.6 m)
  expect_error(in->inputs, {"curr_gripper", "history 1", "z = 3.0", "outside the workspace bounds"});
  in = make_inputs(config_, 1, 2, 8);
  for (int k = 3; k < 7; ++k) in->curr_gripper[static_cast<size_t>(k)] = 0.0f;
  expect_error(in->inputs, {"curr_gripper", "zero quaternion"});
}

TEST_F(BadInput, BeyondThePreparedLimits) {
  auto in3 = make_inputs(config_, 3, 2, 8);
  expect_error(in3->inputs, {"batch 3", "prepared maximum 2"}, {}, 48);
  PolicyInputs in = inputs_->inputs;
  in.traj_len = 3;
  expect_error(in, {"trajectory length 3", "[1, 2]"}, {}, 24);
  in.traj_len = 0;
  expect_error(in, {"trajectory length 0"});
}

TEST_F(BadInput, WrongOutputSizeAndUnpreparedEngine) {
  expect_error(inputs_->inputs, {"output", "16 floats"}, {}, 15);
  auto fresh = Engine::load(path_);
  ASSERT_TRUE(fresh.is_ok());
  std::vector<float> out(16);
  const Status st = fresh.value()->infer(inputs_->inputs, {}, out);
  ASSERT_FALSE(st.is_ok());
  EXPECT_NE(st.message().find("not prepared"), std::string::npos);
}

TEST_F(BadInput, InjectedNoiseShapesAndValues) {
  std::vector<float> init(18), pos(4 * 6), rot(4 * 12);
  InjectedNoise n;
  n.init = TensorSpan::of(init, {1, 2, 9});
  n.pos_steps = TensorSpan::of(pos, {4, 1, 2, 3});
  n.rot_steps = TensorSpan::of(std::span<const float>(rot).subspan(0, 36), {3, 1, 2, 6});
  NoiseSource src;
  src.injected = &n;
  expect_error(inputs_->inputs, {"noise_rot_steps", "expected shape (4, 1, 2, 6)", "got (3, 1, 2, 6)"}, src);
  n.rot_steps = TensorSpan::of(rot, {4, 1, 2, 6});
  pos[5] = std::numeric_limits<float>::quiet_NaN();
  expect_error(inputs_->inputs, {"noise_pos_steps", "NaN"}, src);
  pos[5] = 0.0f;
  std::vector<float> out(16);
  EXPECT_TRUE(engine_->infer(inputs_->inputs, src, out).is_ok());
}

TEST(BadPolicy, MissingOrCorruptFileNamesTheFile) {
  auto e = Engine::load("/nonexistent/dir/policy.i2a");
  ASSERT_FALSE(e.is_ok());
  EXPECT_NE(e.status().message().find("policy.i2a"), std::string::npos) << e.status().message();
}

}  // namespace
}  // namespace i2a::runtime
