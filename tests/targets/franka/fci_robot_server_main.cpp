// fci_robot_server: the simulated FCI of fci_robot_server.h as a process,
// for `i2a move --target franka --robot-ip 127.0.0.1` (one client, one or
// more motions). It exits when the client disconnects (or after
// --seconds), checks every command it received against the model's
// libfranka limits (and, with --goal, the end at the goal at rest) and
// prints what it received.
//
// usage: fci_robot_server [--model panda|fr3] [--from q1,..,q7] [--goal q1,..,q7]
//                         [--reflex-at TICK] [--silent-at TICK] [--seconds S]
// exit: 0 the stream is inside the limits, 1 a violation (named), 2 usage,
//       3 no client / no motion.
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include <stdexcept>  // research_interface/robot/error.h needs it

#include <research_interface/robot/error.h>

#include "fci_robot_server.h"

namespace {

using i2a::robot::JointVector;

bool parse_joints(const char* text, JointVector* q) {
  const char* p = text;
  for (int j = 0; j < i2a::robot::kArmDof; ++j) {
    char* end = nullptr;
    (*q)[j] = std::strtod(p, &end);
    if (end == p) return false;
    p = end;
    if (j + 1 < i2a::robot::kArmDof) {
      if (*p != ',') return false;
      ++p;
    }
  }
  return *p == '\0';
}

int usage(const char* why) {
  std::fprintf(stderr,
               "fci_robot_server: %s\nusage: fci_robot_server [--model panda|fr3] [--from q1,..,q7] "
               "[--goal q1,..,q7] [--reflex-at TICK] [--silent-at TICK] [--seconds S]\n",
               why);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  i2a::franka_test::FciServerConfig config;
  JointVector goal{};
  bool with_goal = false;
  double seconds = 60.0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const char* v = i + 1 < argc ? argv[i + 1] : nullptr;
    if (v == nullptr) return usage(("missing value after " + a).c_str());
    ++i;
    if (a == "--model") {
      if (std::strcmp(v, "panda") == 0) {
        config.model = i2a::robot::RobotModel::kPanda;
      } else if (std::strcmp(v, "fr3") == 0) {
        config.model = i2a::robot::RobotModel::kFr3;
      } else {
        return usage("--model: expected panda or fr3");
      }
    } else if (a == "--from") {
      if (!parse_joints(v, &config.initial_q)) return usage("--from: expected 7 comma-separated angles");
    } else if (a == "--goal") {
      if (!parse_joints(v, &goal)) return usage("--goal: expected 7 comma-separated angles");
      with_goal = true;
    } else if (a == "--reflex-at") {
      config.reflex_at_motion_tick = std::atoll(v);
      config.reflex_error =
          static_cast<int>(research_interface::robot::Error::kJointMotionGeneratorVelocityLimitsViolation);
    } else if (a == "--silent-at") {
      config.stop_states_at_motion_tick = std::atoll(v);
    } else if (a == "--seconds") {
      seconds = std::atof(v);
      if (!(seconds > 0)) return usage("--seconds: expected > 0");
    } else {
      return usage(("unknown argument '" + a + "'").c_str());
    }
  }
  i2a::franka_test::FciRobotServer server(config);
  if (const i2a::Status st = server.start(); !st.is_ok()) {
    std::fprintf(stderr, "fci_robot_server: %s\n", st.message().c_str());
    return 3;
  }
  std::printf("listening on 127.0.0.1:1337 (%s)\n", i2a::robot::robot_model_name(config.model));
  std::fflush(stdout);
  const bool disconnected = server.wait_for_disconnect(seconds);
  server.stop();
  const i2a::franka_test::ServerCounters& c = server.counters();
  std::printf("%lld motions, %zu commands, %lld states, %lld lost ticks, %lld late commands, %lld StopMove%s\n",
              static_cast<long long>(c.motions), server.commands().size(), static_cast<long long>(c.states_sent),
              static_cast<long long>(c.lost_ticks), static_cast<long long>(c.late_commands),
              static_cast<long long>(c.stop_moves), disconnected ? "" : " (client still connected at the end)");
  if (!server.error().empty()) std::printf("server: %s\n", server.error().c_str());
  if (c.motions == 0) {
    std::fprintf(stderr, "fci_robot_server: no motion\n");
    return 3;
  }
  // With a fault the motion did not end: check the stream up to it.
  const bool ends = with_goal && config.reflex_at_motion_tick < 0 && config.stop_states_at_motion_tick < 0;
  const i2a::Status check =
      i2a::franka_test::check_command_stream(config.model, server.commands(), c.start_q, ends ? &goal : nullptr);
  if (!check.is_ok()) {
    std::printf("VIOLATION: %s\ncommands around it (index, state answered, ticks carried before, joint 1 q, v, a):\n",
                check.message().c_str());
    size_t worst = 0;  // the first command outside the limits is named in the message; show its neighbourhood
    std::sscanf(check.message().c_str(), "command %zu", &worst);
    const auto& cs = server.commands();
    for (size_t i = worst >= 4 ? worst - 4 : 0; i < cs.size() && i <= worst + 2; ++i) {
      std::printf("  %zu %llu %d %.9f %.6f %.3f\n", i, static_cast<unsigned long long>(cs[i].state_id),
                  cs[i].carried_before, cs[i].q_c[0], cs[i].v[0], cs[i].a[0]);
    }
    return 1;
  }
  std::printf("every command inside the %s limits%s\n", i2a::robot::robot_model_name(config.model),
              ends ? ", the last at the goal at rest with motion_generation_finished" : "");
  return 0;
}
