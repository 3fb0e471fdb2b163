// i2a move: one joint motion on a robot through the project's 1 kHz loop
// (control/joint_move.h: ChunkPlanner + ControlLoop + the target).
//
// usage: i2a move --to q1,..,q7 [--target sim|franka|can] [--robot-ip IP] [--model panda|fr3]
//                 [--arm-config FILE] [--interface IF]
//                 [--rt enforce|try|off] [--cpu N] [--from q1,..,q7] [--timeout S]
//                 [--scene CLOUD [--base x,y,z,yaw] [--margin M] [--table-z Z | --no-table] [--opening W]]
//                 [--report TICKS.csv] [--recover] [--sim-missed-ticks N]
// --target sim (default): the simulated Franka, paced by clock_nanosleep at
// 1 kHz, starting at --from (default the ready pose); like the FCI it stops
// after 20 consecutive missed ticks (--sim-missed-ticks: another count, for
// a host without real-time scheduling). --target franka: the
// robot at --robot-ip over libfranka (this i2a must be built with
// -DI2A_WITH_LIBFRANKA=ON); --recover runs libfranka's automatic error
// recovery first (only on request). --target can: the CAN motor arm of
// --arm-config (docs/can.md) on its bus (--interface overrides the config's),
// paced at 1 kHz; its motors are enabled first and, after the motion, hold
// the goal (they are not disabled: an arm whose motors let go falls).
// --scene: the path is collision-checked
// against that cloud (scene frame, base as i2a check) before anything moves.
// Exit codes: 0 at the goal; 3 refused by the collision check (nothing
// moved); 1 anything else (the robot's error, a bad file; the last ticks go
// to stderr and, with --report, all kept ticks to the CSV); 2 usage.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "control/joint_move.h"
#include "control/monotonic_pacer.h"
#include "control/safety_path_verifier.h"
#include "robot/franka_model.h"
#include "safety/chunk_check.h"
#include "safety/scene.h"
#include "targets/can/arm_config.h"
#include "targets/can/can_bus_target.h"
#include "targets/sim/sim_target.h"
#include "tools/i2a/cli_inputs.h"
#include "tools/i2a/commands.h"
#ifdef I2A_WITH_LIBFRANKA
#include "targets/franka/franka_target.h"
#endif

namespace i2a::cli {
namespace {

constexpr const char* kUsage =
    "usage: i2a move --to q1,..,q7 [--target sim|franka|can] [--robot-ip IP] [--model panda|fr3]\n"
    "                [--arm-config FILE] [--interface IF]\n"
    "                [--rt enforce|try|off] [--cpu N] [--from q1,..,q7] [--timeout S]\n"
    "                [--scene CLOUD [--base x,y,z,yaw] [--margin M] [--table-z Z | --no-table] [--opening W]]\n"
    "                [--report TICKS.csv] [--recover] [--sim-missed-ticks N]\n"
    "exit: 0 at the goal, 3 refused by the collision check, 1 error (robot, file), 2 usage\n";

int usage_error(const std::string& msg) {
  std::fprintf(stderr, "i2a move: %s\n%s", msg.c_str(), kUsage);
  return 2;
}

std::string joints(const robot::JointVector& q) {
  std::string out;
  for (int j = 0; j < robot::kArmDof; ++j) {
    char buffer[32];
    std::snprintf(buffer, sizeof(buffer), "%s%.4f", j > 0 ? "," : "", q[j]);
    out += buffer;
  }
  return out;
}

bool to_joints(const std::vector<double>& list, robot::JointVector* q) {
  if (list.size() != static_cast<size_t>(robot::kArmDof)) return false;
  for (int j = 0; j < robot::kArmDof; ++j) (*q)[j] = list[static_cast<size_t>(j)];
  return true;
}

}  // namespace

int move_main(int argc, char** argv) {
  std::string target_name = "sim", robot_ip, scene_path, report_path, arm_config_path, interface;
  robot::RobotModel model = robot::RobotModel::kPanda;
  control::JointMoveOptions options;
  options.rt = control::RtMode::kTry;
  std::optional<robot::JointVector> goal, from;
  safety::SceneOptions scene_options;
  safety::CheckOptions check_options;
  bool recover = false;
  int sim_missed_ticks = 20;
  std::vector<double> list;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const char* v = i + 1 < argc ? argv[i + 1] : nullptr;
    auto need = [&](const char* what) -> bool {
      if (v == nullptr) return false;
      ++i;
      (void)what;
      return true;
    };
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    } else if (a == "--to" || a == "--from") {
      robot::JointVector q;
      if (!need("q") || !parse_list(v, 7, &list) || !to_joints(list, &q)) {
        return usage_error(a + ": expected 7 comma-separated finite joint angles (rad)");
      }
      (a == "--to" ? goal : from) = q;
    } else if (a == "--target") {
      if (!need("target") || (std::strcmp(v, "sim") != 0 && std::strcmp(v, "franka") != 0 && std::strcmp(v, "can") != 0)) {
        return usage_error("--target: expected sim, franka or can");
      }
      target_name = v;
    } else if (a == "--arm-config") {
      if (!need("file")) return usage_error("--arm-config needs a CAN arm config file");
      arm_config_path = v;
    } else if (a == "--interface") {
      if (!need("if")) return usage_error("--interface needs a CAN interface name");
      interface = v;
    } else if (a == "--robot-ip") {
      if (!need("ip")) return usage_error("--robot-ip needs an address");
      robot_ip = v;
    } else if (a == "--model") {
      if (!need("model") || (std::strcmp(v, "panda") != 0 && std::strcmp(v, "fr3") != 0)) {
        return usage_error("--model: expected panda or fr3");
      }
      model = std::strcmp(v, "fr3") == 0 ? robot::RobotModel::kFr3 : robot::RobotModel::kPanda;
    } else if (a == "--rt") {
      if (!need("rt")) return usage_error("--rt needs enforce, try or off");
      if (Status st = control::parse_rt_mode(v, &options.rt); !st.is_ok()) return usage_error(st.message());
    } else if (a == "--cpu") {
      double cpu = 0;
      if (!need("cpu") || !parse_number(v, &cpu) || cpu < -1 || cpu != std::floor(cpu)) {
        return usage_error("--cpu: expected a CPU number");
      }
      options.cpu = static_cast<int>(cpu);
    } else if (a == "--timeout") {
      if (!need("s") || !parse_number(v, &options.timeout_s) || !(options.timeout_s > 0)) {
        return usage_error("--timeout: expected seconds > 0");
      }
    } else if (a == "--scene") {
      if (!need("cloud")) return usage_error("--scene needs a cloud file");
      scene_path = v;
    } else if (a == "--base") {
      if (!need("base") || !parse_list(v, 4, &list)) return usage_error("--base: expected x,y,z,yaw");
      scene_options.base = safety::base_from_xyz_yaw(list[0], list[1], list[2], list[3]);
    } else if (a == "--margin") {
      if (!need("m") || !parse_number(v, &check_options.margin)) return usage_error("--margin: expected metres");
    } else if (a == "--table-z") {
      if (!need("z") || !parse_number(v, &scene_options.table_z)) return usage_error("--table-z: expected metres");
    } else if (a == "--no-table") {
      scene_options.table = false;
    } else if (a == "--opening") {
      if (!need("w") || !parse_number(v, &options.gripper_opening) || options.gripper_opening < 0 ||
          options.gripper_opening > robot::kMaxGripperOpening) {
        return usage_error("--opening: expected metres in [0, 0.08]");
      }
    } else if (a == "--report") {
      if (!need("file")) return usage_error("--report needs a file");
      report_path = v;
    } else if (a == "--sim-missed-ticks") {
      double n = 0;
      if (!need("n") || !parse_number(v, &n) || n < 1 || n > 1e6 || n != std::floor(n)) {
        return usage_error("--sim-missed-ticks: expected a count of ticks >= 1");
      }
      sim_missed_ticks = static_cast<int>(n);
    } else if (a == "--recover") {
      recover = true;
    } else {
      return usage_error("unknown argument '" + a + "'");
    }
  }
  if (!goal) return usage_error("--to is required");
  if (target_name == "franka" && robot_ip.empty()) return usage_error("--target franka needs --robot-ip");
  if (target_name != "sim" && from) return usage_error("--from is for the simulator (the robot is where it is)");
  if (target_name == "can" && arm_config_path.empty()) return usage_error("--target can needs --arm-config");
  if (target_name != "can" && (!arm_config_path.empty() || !interface.empty())) {
    return usage_error("--arm-config and --interface are for --target can");
  }
  options.goal = *goal;

  // The target.
  control::MonotonicPacer pacer;
  std::unique_ptr<targets::RobotTarget> target;
  std::unique_ptr<can::CanBusTarget> can_arm;
  if (target_name == "can") {
    auto config = can::read_arm_config(arm_config_path);
    if (!config.is_ok()) {
      std::fprintf(stderr, "i2a move: %s\n", config.status().message().c_str());
      return 1;
    }
    if (!interface.empty()) config.value().bus.interface = interface;
    can::CanBusTargetOptions open_options;
    open_options.pacer = &pacer;
    auto opened = can::CanBusTarget::open(config.value(), open_options);
    if (!opened.is_ok()) {
      std::fprintf(stderr, "i2a move: %s\n", opened.status().message().c_str());
      return 1;
    }
    can_arm = std::move(opened.value());
    options.pacer = &pacer;
  } else if (target_name == "sim") {
    targets::SimConfig sim;
    sim.model = robot::franka_arm(model);
    sim.initial_q = from.value_or(robot::kReadyPose);
    sim.pacer = &pacer;
    sim.max_missed_ticks = sim_missed_ticks;
    sim.gripper_initial_width = options.gripper_opening;
    target = std::make_unique<targets::SimTarget>(sim);
    options.pacer = &pacer;
  } else {
#ifdef I2A_WITH_LIBFRANKA
    targets::FrankaConfig config;
    config.host = robot_ip;
    config.model = model;
    config.rt = options.rt;
    config.with_gripper = false;
    std::unique_ptr<targets::FrankaTarget> franka;
    if (Status st = targets::FrankaTarget::connect(config, &franka); !st.is_ok()) {
      std::fprintf(stderr, "i2a move: %s\n", st.message().c_str());
      return 1;
    }
    if (recover) {
      if (const targets::TargetError e = franka->recover(); e != targets::TargetError::kNone) {
        std::fprintf(stderr, "i2a move: error recovery failed: %s (%s)\n", targets::target_error_name(e),
                     franka->last_error_message().c_str());
        return 1;
      }
    }
    target = std::move(franka);
#else
    std::fprintf(stderr,
                 "i2a move: --target franka: this i2a was built without libfranka (configure with "
                 "-DI2A_WITH_LIBFRANKA=ON, docs/control.md)\n");
    return 1;
#endif
  }
  (void)recover;
  targets::RobotTarget& robot = can_arm ? static_cast<targets::RobotTarget&>(can_arm->target()) : *target;
  // The check takes the arm from the target: the Franka's capsules, or a
  // CAN arm's chain and spheres from its config.
  check_options.model = robot.model();
  scene_options.arm = robot.model();

  // The collision check, when a scene is given: against the cloud taken at
  // the robot's current state.
  std::unique_ptr<safety::Scene> scene;
  std::unique_ptr<safety::ChunkChecker> checker;
  std::unique_ptr<control::SafetyPathVerifier> verifier;
  if (!scene_path.empty()) {
    auto cloud = read_cloud(scene_path);
    if (!cloud.is_ok()) {
      std::fprintf(stderr, "i2a move: %s\n", cloud.status().message().c_str());
      return 1;
    }
    targets::RobotState state;
    if (const targets::TargetError e = robot.read_once(&state); e != targets::TargetError::kNone) {
      std::fprintf(stderr, "i2a move: reading the robot state: %s\n", targets::target_error_name(e));
      return 1;
    }
    auto built = safety::Scene::build(cloud.value(), state.q, options.gripper_opening, scene_options);
    if (!built.is_ok()) {
      std::fprintf(stderr, "i2a move: scene '%s': %s\n", scene_path.c_str(), built.status().message().c_str());
      return 1;
    }
    scene = std::make_unique<safety::Scene>(std::move(built.value()));
    auto created = safety::ChunkChecker::create(*scene, check_options);
    if (!created.is_ok()) return usage_error(created.status().message());
    checker = std::make_unique<safety::ChunkChecker>(std::move(created.value()));
    verifier = std::make_unique<control::SafetyPathVerifier>(*checker);
    options.verifier = verifier.get();
  }

  const control::JointMoveReport report = control::run_joint_move(robot, options);
  if (report.status.is_ok()) {
    std::printf("moved %s (%s) from %s to %s: %lld ticks, %lld missed, %lld commands rate-limited\n",
                target_name.c_str(), robot.model().name_cstr(), joints(report.start_q).c_str(),
                joints(report.final_q).c_str(), static_cast<long long>(report.ticks),
                static_cast<long long>(report.missed_ticks), static_cast<long long>(report.limit_interventions));
  } else {
    std::fprintf(stderr, "i2a move: %s\n", report.status.message().c_str());
#ifdef I2A_WITH_LIBFRANKA
    if (auto* franka = dynamic_cast<targets::FrankaTarget*>(target.get()); franka != nullptr && report.error != targets::TargetError::kNone) {
      std::fprintf(stderr, "i2a move: libfranka: %s\n", franka->last_error_message().c_str());
    }
#endif
    if (can_arm && can_arm->target().last_fault().kind != can::BusFaultKind::kNone) {
      std::fprintf(stderr, "i2a move: CAN bus: %s\n", can_arm->target().last_fault().message.data());
    }
  }
  if (!report.status.is_ok() && !report.last_ticks.empty()) {
    const size_t n = std::min<size_t>(5, report.last_ticks.size());
    std::fprintf(stderr, "i2a move: last %zu of %lld ticks (tick elapsed chunk mode: commanded q):\n", n,
                 static_cast<long long>(report.ticks));
    for (size_t i = report.last_ticks.size() - n; i < report.last_ticks.size(); ++i) {
      const control::TickRecord& r = report.last_ticks[i];
      std::fprintf(stderr, "  %lld %d %llu %d: %s\n", static_cast<long long>(r.tick), r.elapsed,
                   static_cast<unsigned long long>(r.chunk_id), r.mode, joints(r.q_c).c_str());
    }
  }
  if (!report_path.empty()) {
    const Status written = control::write_tick_csv(report_path, report.status.is_ok() ? "ok" : report.status.message(),
                                                   report.last_ticks, report.ticks);
    if (!written.is_ok()) std::fprintf(stderr, "i2a move: %s\n", written.message().c_str());
  }
  if (report.rejected) return 3;
  return report.status.is_ok() ? 0 : 1;
}

}  // namespace i2a::cli
