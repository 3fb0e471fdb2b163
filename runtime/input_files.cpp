#include "runtime/input_files.h"

#include <filesystem>

namespace i2a::runtime {
namespace {

Result<NpyArray> load(const std::string& dir, const char* name, bool required, bool* present) {
  const std::string path = dir + "/" + name + ".npy";
  std::error_code ec;
  *present = std::filesystem::exists(path, ec);
  if (!*present) {
    if (required) return Status::error("input file '" + path + "': missing");
    return NpyArray{};
  }
  return read_npy(path);
}

Status as_float_span(const std::string& dir, const char* name, const NpyArray& a, TensorSpan* span) {
  if (a.dtype != NpyDtype::kF32) {
    return Status::error("input file '" + dir + "/" + name + ".npy': expected dtype float32 (<f4), got " +
                         npy_dtype_descr(a.dtype));
  }
  if (a.shape.empty() || a.shape.size() > span->shape.size()) {
    return Status::error("input file '" + dir + "/" + name + ".npy': rank " + std::to_string(a.shape.size()) +
                         " is not that of an input array");
  }
  span->data = std::span<const float>(a.f32(), static_cast<size_t>(a.num_elements()));
  span->ndim = static_cast<int>(a.shape.size());
  for (size_t i = 0; i < a.shape.size(); ++i) span->shape[i] = a.shape[i];
  return Status::ok();
}

}  // namespace

Result<std::unique_ptr<LoadedInputs>> load_input_dir(const std::string& dir, const model_format::PolicyConfig& c) {
  auto out = std::make_unique<LoadedInputs>();
  struct Entry {
    const char* name;
    NpyArray* array;
    TensorSpan* span;
    bool required;
  };
  const Entry entries[] = {
      {"rgb_obs", &out->rgb, &out->inputs.rgb, true},
      {"pcd_obs", &out->pcd, &out->inputs.pcd, true},
      {"curr_gripper", &out->curr_gripper, &out->inputs.curr_gripper, true},
      {"instruction", &out->instruction, &out->inputs.instruction, c.use_instruction},
      {"gt_matrix", &out->gt_matrix, &out->inputs.gt_matrix, c.has_transformation_token()},
  };
  for (const Entry& e : entries) {
    bool present = false;
    auto a = load(dir, e.name, e.required, &present);
    if (!a.is_ok()) return a.status();
    if (!present) continue;
    *e.array = std::move(a.value());
    I2A_RETURN_IF_ERROR(as_float_span(dir, e.name, *e.array, e.span));
  }
  bool present = false;
  auto mask = load(dir, "trajectory_mask", false, &present);
  if (!mask.is_ok()) return mask.status();
  out->inputs.traj_len = 1;
  if (present) {
    const NpyArray& m = mask.value();
    if (m.dtype != NpyDtype::kBool) {
      return Status::error("input file '" + dir + "/trajectory_mask.npy': expected dtype bool (|b1), got " +
                           npy_dtype_descr(m.dtype));
    }
    if (m.shape.size() != 2 || m.shape[1] < 1) {
      return Status::error("input file '" + dir + "/trajectory_mask.npy': expected shape (B, L), got " +
                           m.shape_string());
    }
    if (out->rgb.shape.empty() || m.shape[0] != out->rgb.shape[0]) {
      return Status::error("input file '" + dir + "/trajectory_mask.npy': batch " + std::to_string(m.shape[0]) +
                           " does not match rgb_obs " + out->rgb.shape_string());
    }
    out->inputs.traj_len = m.shape[1];
  }
  return out;
}

Result<std::unique_ptr<LoadedNoise>> load_noise_dir(const std::string& dir) {
  auto out = std::make_unique<LoadedNoise>();
  struct Entry {
    const char* name;
    NpyArray* array;
    TensorSpan* span;
  };
  const Entry entries[] = {{"noise_init", &out->init, &out->noise.init},
                           {"noise_pos_steps", &out->pos_steps, &out->noise.pos_steps},
                           {"noise_rot_steps", &out->rot_steps, &out->noise.rot_steps}};
  for (const Entry& e : entries) {
    bool present = false;
    auto a = load(dir, e.name, true, &present);
    if (!a.is_ok()) return a.status();
    *e.array = std::move(a.value());
    I2A_RETURN_IF_ERROR(as_float_span(dir, e.name, *e.array, e.span));
  }
  return out;
}

Result<std::unique_ptr<LoadedDecisions>> load_decisions_dir(const std::string& dir) {
  auto out = std::make_unique<LoadedDecisions>();
  bool present = false;
  auto a = load(dir, "fps_indices", true, &present);
  if (!a.is_ok()) return a.status();
  out->fps_indices = std::move(a.value());
  const NpyArray& f = out->fps_indices;
  if (f.dtype != NpyDtype::kI64) {
    return Status::error("decisions file '" + dir + "/fps_indices.npy': expected dtype int64 (<i8), got " +
                         npy_dtype_descr(f.dtype));
  }
  if (f.shape.size() != 2) {
    return Status::error("decisions file '" + dir + "/fps_indices.npy': expected shape (B, nfps), got " +
                         f.shape_string());
  }
  out->decisions.batch = f.shape[0];
  out->decisions.count = f.shape[1];
  out->decisions.fps_indices = std::span<const int64_t>(f.i64(), static_cast<size_t>(f.shape[0] * f.shape[1]));
  return out;
}

}  // namespace i2a::runtime
