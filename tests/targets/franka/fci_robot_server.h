// FciRobotServer: a simulated FCI (the Franka's side of libfranka's
// protocol) for running the whole loop over libfranka here: it listens on
// 127.0.0.1:1337 as the robot does, answers Connect, Move, StopMove and
// AutomaticErrorRecovery with the research_interface messages of the
// libfranka tree it is built against, and streams robot states over UDP at
// 1 kHz (absolute CLOCK_MONOTONIC deadlines), idle or moving, like the
// real controller, whether or not the client keeps up.
//
// Why not libfranka's MockServer (test/mock_server.h): it is scripted
// step by step over blocking sockets, so it cannot stream states while it
// waits for a TCP request, and Robot::readOnce discards every state already
// buffered: a whole motion needs a robot that keeps streaming.
//
// The robot's rules for a joint position motion (as targets/sim):
//   - tracking is ideal: the measured q is the last applied command;
//   - the command answering state i (message_id i) is applied on the next
//     tick if it arrived before that tick's state went out; otherwise it is
//     lost (recorded as late) and the last command is carried on with
//     constant acceleration (libfranka: "FCI assumes a constant
//     acceleration model"), as it is for the ticks the client skipped;
//   - each applied command's velocity, acceleration and jerk are the
//     backward differences against that history (what the controller checks);
//   - motion_generation_finished ends the motion: the next state is idle
//     and the Move request is answered kSuccess.
// Faults on request: a reflex at a given motion tick (robot_mode kReflex,
// the reflex_reason flag set, Move answered kReflexAborted), or no more
// states from a given motion tick on (the client's UDP receive times out).
//
// The server thread allocates nothing after start() (the record is
// reserved), so zero-allocation counts taken in the client during a motion
// see only the client's own allocations.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <thread>
#include <vector>

#include "common/status.h"
#include "robot/franka_model.h"
#include "robot/joint_types.h"

namespace i2a::franka_test {

struct FciServerConfig {
  robot::RobotModel model = robot::RobotModel::kPanda;
  robot::JointVector initial_q = robot::kReadyPose;
  int64_t reflex_at_motion_tick = -1;        // >= 0: reflex on this tick of the motion
  int reflex_error = 0;                      // research_interface::robot::Error index of the reflex
  int64_t stop_states_at_motion_tick = -1;   // >= 0: no state from this tick of the motion on
  int realtime_priority = 90;                // SCHED_FIFO for the server thread when permitted (0: none)
  size_t max_commands = 120000;              // recorded commands (2 min at 1 kHz)
};

// One applied command with the differences the controller computed.
struct ServerCommand {
  uint64_t state_id = 0;      // the state it answered (its message_id)
  int64_t motion_tick = 0;    // tick of the motion on which it was applied (first: 1)
  int carried_before = 0;     // ticks carried on (no command) just before it
  bool finished = false;      // motion_generation_finished
  robot::JointVector q_c{};        // the command
  robot::JointVector q_before{};   // the commanded position it follows (carried on)
  robot::JointVector v{}, a{}, j{};  // backward differences, rad/s, rad/s^2, rad/s^3
};

struct ServerCounters {
  int64_t motions = 0;          // Move requests
  int64_t states_sent = 0;
  int64_t lost_ticks = 0;       // motion ticks without an applied command
  int64_t late_commands = 0;    // commands that arrived after the next state went out
  int64_t stop_moves = 0, recoveries = 0, unexpected_requests = 0;
  bool client_disconnected = false;
  robot::JointVector start_q{};  // the measured q when the last motion started
};

class FciRobotServer {
 public:
  explicit FciRobotServer(const FciServerConfig& config);
  ~FciRobotServer();  // stops the thread
  FciRobotServer(const FciRobotServer&) = delete;
  FciRobotServer& operator=(const FciRobotServer&) = delete;

  // Binds 127.0.0.1:1337 and starts the thread; errors name the port.
  Status start();
  // Stops streaming and joins the thread (idempotent). Read the record after it.
  void stop();
  // Waits up to `seconds` for the client to close its connection (true if it did).
  bool wait_for_disconnect(double seconds) const;

  const std::vector<ServerCommand>& commands() const { return commands_; }
  const ServerCounters& counters() const { return counters_; }
  std::string error() const { return error_; }  // a protocol error the server met, if any

 private:
  void run() noexcept;

  FciServerConfig config_;
  int listen_fd_ = -1;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> disconnected_{false};
  std::vector<ServerCommand> commands_;
  ServerCounters counters_;
  std::string error_;
};

// Checks a recorded command stream against the model's libfranka limits
// (motion/joint_limits.h: velocity bounds at the position the command
// follows, acceleration and jerk), the first command against the measured
// start, and the end (motion_generation_finished on the last command only,
// at `goal` within 1e-9 rad with zero velocity and acceleration). The
// message names the first violation: command index, joint, value, limit.
Status check_command_stream(robot::RobotModel model, const std::vector<ServerCommand>& commands,
                            const robot::JointVector& start_q, const robot::JointVector* goal);

}  // namespace i2a::franka_test
