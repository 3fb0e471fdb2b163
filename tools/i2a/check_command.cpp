// i2a check: the collision check of one action chunk (safety/chunk_check.h).
//
// usage: i2a check --scene CLOUD(.ply|.npy) --q0 Q.txt --chunk CHUNK.npy
//                  [--robot panda|fr3 | --arm-config ARM.conf] [--base x,y,z,yaw] [--margin M] [--opening W]
//                  [--quat xyzw|wxyz] [--workspace x0,y0,z0,x1,y1,z1] [--table-z Z | --no-table]
//                  [--held CLOUD] [--resolution R] [--json OUT]
// CHUNK: the runtime's output, (1, L, 8) or (L, 8), scene frame: xyz,
// quaternion (xyzw unless --quat wxyz), openness. Q.txt: the 7 joint angles
// of the current state (at rest). --opening: the gripper's current opening
// in metres (default: the arm's largest, open). --arm-config: a CAN arm's
// config (docs/can.md): its chain, spheres, ranges and gripper are checked
// instead of the Franka's. Defaults: Panda, RLBench base
// (-0.30, 0, 0.752, yaw 0), margin 0.01 m, table plane at z 0.75, no walls.
// Exit codes: 0 accepted; 3 rejected (the JSON and one stderr line say why);
// 1 bad input; 2 usage.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "common/npy.h"
#include "goal/file_io.h"
#include "goal/ply_io.h"
#include "robot/franka_model.h"
#include "safety/chunk_check.h"
#include "safety/chunk_io.h"
#include "safety/scene.h"
#include "targets/can/arm_config.h"
#include "targets/can/can_arm_model.h"
#include "tools/i2a/cli_inputs.h"
#include "tools/i2a/commands.h"

namespace i2a::cli {
namespace {

constexpr const char* kUsage =
    "usage: i2a check --scene CLOUD(.ply|.npy) --q0 Q.txt --chunk CHUNK.npy [--robot panda|fr3 | --arm-config ARM.conf]\n"
    "                 [--base x,y,z,yaw] [--margin M] [--opening W] [--quat xyzw|wxyz] [--workspace x0,y0,z0,x1,y1,z1]\n"
    "                 [--table-z Z | --no-table] [--held CLOUD] [--resolution R] [--json OUT]\n"
    "exit: 0 accepted, 3 rejected (JSON and one stderr line say why), 1 bad input, 2 usage\n";

int usage_error(const std::string& msg) {
  std::fprintf(stderr, "i2a check: %s\n%s", msg.c_str(), kUsage);
  return 2;
}

int input_error(const std::string& msg) {
  std::fprintf(stderr, "i2a check: %s\n", msg.c_str());
  return 1;
}

Status write_text(const std::string& path, const std::string& text) {
  const size_t slash = path.find_last_of('/');
  goal::StagedOutputs staged(slash == std::string::npos ? "." : path.substr(0, slash));
  I2A_RETURN_IF_ERROR(staged.stage(slash == std::string::npos ? path : path.substr(slash + 1), text));
  return staged.commit();
}

}  // namespace

int check_main(int argc, char** argv) {
  std::string scene_path, q0_path, chunk_path, json_path, held_path, arm_config_path, robot_name;
  safety::SceneOptions scene_options;
  safety::CheckOptions check_options;
  safety::QuaternionLayout layout = safety::QuaternionLayout::kXyzw;
  double opening = std::nan("");  // default: the arm's largest opening
  std::vector<double> list;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    }
    if (a == "--no-table") {
      scene_options.table = false;
      continue;
    }
    if (i + 1 >= argc) return usage_error("missing value after " + a);
    const std::string v = argv[++i];
    if (a == "--scene") {
      scene_path = v;
    } else if (a == "--q0") {
      q0_path = v;
    } else if (a == "--chunk") {
      chunk_path = v;
    } else if (a == "--json") {
      json_path = v;
    } else if (a == "--held") {
      held_path = v;
    } else if (a == "--arm-config") {
      arm_config_path = v;
    } else if (a == "--robot") {
      robot_name = v;
      if (v == "panda") check_options.model = robot::panda_arm();
      else if (v == "fr3") check_options.model = robot::fr3_arm();
      else return usage_error("--robot: expected panda or fr3, got '" + v + "'");
    } else if (a == "--quat") {
      if (v == "xyzw") layout = safety::QuaternionLayout::kXyzw;
      else if (v == "wxyz") layout = safety::QuaternionLayout::kWxyz;
      else return usage_error("--quat: expected xyzw or wxyz, got '" + v + "'");
    } else if (a == "--base") {
      if (!parse_list(v, 4, &list)) return usage_error("--base: expected x,y,z,yaw (4 finite numbers), got '" + v + "'");
      scene_options.base = safety::base_from_xyz_yaw(list[0], list[1], list[2], list[3]);
    } else if (a == "--workspace") {
      if (!parse_list(v, 6, &list)) return usage_error("--workspace: expected x0,y0,z0,x1,y1,z1, got '" + v + "'");
      scene_options.workspace =
          safety::WorkspaceBox{Eigen::Vector3d(list[0], list[1], list[2]), Eigen::Vector3d(list[3], list[4], list[5])};
    } else if (a == "--margin") {
      if (!parse_number(v, &check_options.margin)) return usage_error("--margin: expected a number of metres");
    } else if (a == "--opening") {
      if (!parse_number(v, &opening) || !(opening >= 0.0)) return usage_error("--opening: expected metres, at least 0");
    } else if (a == "--table-z") {
      if (!parse_number(v, &scene_options.table_z)) return usage_error("--table-z: expected a height in metres");
    } else if (a == "--resolution") {
      if (!parse_number(v, &scene_options.resolution)) return usage_error("--resolution: expected metres");
    } else {
      return usage_error("unknown argument '" + a + "'");
    }
  }
  if (scene_path.empty() || q0_path.empty() || chunk_path.empty()) {
    return usage_error("--scene, --q0 and --chunk are required");
  }
  if (!arm_config_path.empty()) {
    if (!robot_name.empty()) return usage_error("--robot and --arm-config name two arms: give one");
    Result<can::ArmConfig> config = can::read_arm_config(arm_config_path);
    if (!config.is_ok()) return input_error(config.status().message());
    Result<robot::ArmModel> arm = can::arm_model_from_config(config.value());
    if (!arm.is_ok()) return input_error(arm_config_path + ": " + arm.status().message());
    check_options.model = arm.value();
  }
  scene_options.arm = check_options.model;
  const double widest = check_options.model.max_gripper_opening;
  if (std::isnan(opening)) opening = widest;
  if (opening > widest) {
    char range[96];
    std::snprintf(range, sizeof range, "--opening: expected metres in [0, %g] (the arm's largest opening)", widest);
    return usage_error(range);
  }

  Result<std::vector<Eigen::Vector3d>> cloud = read_cloud(scene_path);
  if (!cloud.is_ok()) return input_error(cloud.status().message());
  std::string q0_text;
  if (Status st = goal::read_file_bytes(q0_path, 4096, &q0_text); !st.is_ok()) return input_error(st.message());
  Result<robot::JointVector> q0 = safety::parse_joint_text(q0_text, q0_path);
  if (!q0.is_ok()) return input_error(q0.status().message());
  Result<NpyArray> chunk_array = read_npy(chunk_path);
  if (!chunk_array.is_ok()) return input_error(chunk_array.status().message());
  Result<std::vector<safety::ChunkPose>> chunk = safety::chunk_from_npy(chunk_array.value(), layout, chunk_path);
  if (!chunk.is_ok()) return input_error(chunk.status().message());
  std::vector<Eigen::Vector3d> held;
  if (!held_path.empty()) {
    Result<std::vector<Eigen::Vector3d>> h = read_cloud(held_path);
    if (!h.is_ok()) return input_error(h.status().message());
    held = std::move(h.value());
    scene_options.held = safety::HeldObjectSource::kGiven;
  }

  safety::Verdict verdict;
  bool finite_q0 = true;
  for (double x : q0.value()) finite_q0 = finite_q0 && std::isfinite(x);
  if (!finite_q0) {
    // A NaN state is a verdict, not a file problem: nothing may move.
    verdict.accepted = false;
    verdict.reason = safety::Reason::kNonFiniteInput;
    verdict.body = "start_state";
  } else {
    Result<safety::Scene> scene = safety::Scene::build(cloud.value(), q0.value(), opening, scene_options, held);
    if (!scene.is_ok()) return input_error(scene.status().message());
    Result<safety::ChunkChecker> checker = safety::ChunkChecker::create(scene.value(), check_options);
    if (!checker.is_ok()) return usage_error(checker.status().message());
    motion::PathStart start;
    start.q = q0.value();
    verdict = checker.value().check(start, opening, chunk.value()).verdict;
  }
  if (!json_path.empty()) {
    if (Status st = write_text(json_path, safety::verdict_json(verdict) + "\n"); !st.is_ok()) {
      return input_error(st.message());
    }
  }
  if (verdict.accepted) {
    std::printf("i2a check: %s\n", safety::verdict_summary(verdict).c_str());
    return 0;
  }
  std::fprintf(stderr, "i2a check: %s\n", safety::verdict_summary(verdict).c_str());
  return 3;
}

}  // namespace i2a::cli
