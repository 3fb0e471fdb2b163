// Shared helpers of the runtime tests: tiny synthetic policies written to a
// temporary file, seeded valid inputs, golden-data access and comparisons.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "common/npy.h"
#include "model_format/policy_config.h"
#include "runtime/policy_engine.h"
#include "runtime/tensor_observer.h"

namespace i2a::runtime::testing {

// A policy small enough for 1000 inferences in a test: F = 48, 8 heads,
// 64 x 64 images, one block per backbone stage, one layer per module.
model_format::PolicyConfig tiny_config(bool imagine2act = true, bool instruction = true, uint32_t cameras = 2,
                                       uint32_t inference_steps = 10);

// Writes a synthetic policy (model_format/synthetic_policy.h) under the
// build directory's test scratch area and returns its path.
std::string write_tiny_policy(model_format::PolicyConfig config, uint64_t seed, const std::string& name);

// A scratch directory (created, emptied) under the build directory, one per
// test case (ctest runs every case in its own process, possibly in parallel).
std::string scratch_dir(const std::string& name);

struct OwnedInputs {
  std::vector<float> rgb, pcd, instruction, curr_gripper, gt_matrix;
  PolicyInputs inputs;
};
// Seeded, valid inputs: rgb in [0, 1], points and gripper inside the
// workspace, unit quaternions, a rotation-plus-translation gt_matrix.
std::unique_ptr<OwnedInputs> make_inputs(const model_format::PolicyConfig& config, int64_t batch, int64_t traj_len,
                                         uint64_t seed);

// The source / build directories: the I2A_SOURCE_DIR / I2A_BUILD_DIR
// environment variables that ctest sets, else the configure-time paths.
std::string source_dir();
std::string build_dir();

// Golden data: empty string when ../shared is absent (tests then skip).
std::string golden_dir();
NpyArray load_golden(const std::string& name);

// Collects every observer event into whole float64 arrays (indices as
// float64 too) by manifest name.
class CapturingObserver : public TensorObserver {
 public:
  void on_tensor(const TensorEvent& e) override;
  std::map<std::string, std::vector<double>> values;
  std::map<std::string, std::vector<int64_t>> shapes;
};

// max |a - b| / max |b| (the relative error).
double rel_error(const std::vector<double>& a, const std::vector<double>& b);
std::vector<double> as_f64(const NpyArray& a);

}  // namespace i2a::runtime::testing
