// Loading an inference's inputs / injected noise from a directory of NumPy
// files named as in the official manifest (see policy_io.h for shapes):
//   inputs: rgb_obs, pcd_obs, curr_gripper (required); instruction (when the
//           policy uses instructions), gt_matrix (Imagine2Act), and
//           trajectory_mask (bool (B, L); absent -> L = 1)
//   noise:  noise_init, noise_pos_steps, noise_rot_steps
//   decisions: fps_indices (int64 (B, nfps), the reference's sampling picks)
// Float inputs must be float32; errors name the file and the problem
// (missing, unreadable, wrong dtype or rank). Shapes against the policy are
// checked by validate_inputs(). Allocates: I/O side, never the hot path.
#pragma once

#include <memory>
#include <string>

#include "common/npy.h"
#include "common/status.h"
#include "model_format/policy_config.h"
#include "runtime/policy_io.h"

namespace i2a::runtime {

struct LoadedInputs {
  NpyArray rgb, pcd, instruction, curr_gripper, gt_matrix;
  PolicyInputs inputs;  // spans into the arrays above
};

struct LoadedNoise {
  NpyArray init, pos_steps, rot_steps;
  InjectedNoise noise;
};

Result<std::unique_ptr<LoadedInputs>> load_input_dir(const std::string& dir, const model_format::PolicyConfig& config);
Result<std::unique_ptr<LoadedNoise>> load_noise_dir(const std::string& dir);

struct LoadedDecisions {
  NpyArray fps_indices;
  InjectedDecisions decisions;
};
Result<std::unique_ptr<LoadedDecisions>> load_decisions_dir(const std::string& dir);

}  // namespace i2a::runtime
