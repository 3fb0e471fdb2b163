#include "fci_robot_server.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <pthread.h>
#include <sched.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>

#include <research_interface/robot/rbk_types.h>
#include <research_interface/robot/service_types.h>

#include "motion/joint_limits.h"
#include "motion/rate_limit.h"
#include "robot/franka_kinematics.h"

namespace i2a::franka_test {
namespace {

namespace ri = research_interface::robot;
using robot::JointVector;
using robot::kArmDof;

constexpr long kPeriodNs = 1000000;

// Reads exactly n bytes (the client sends whole messages; 1 s is a protocol error).
bool read_exact(int fd, void* data, size_t n) {
  auto* bytes = static_cast<uint8_t*>(data);
  size_t done = 0;
  while (done < n) {
    pollfd p{fd, POLLIN, 0};
    if (poll(&p, 1, 1000) <= 0) return false;
    const ssize_t got = recv(fd, bytes + done, n - done, 0);
    if (got <= 0) return false;
    done += static_cast<size_t>(got);
  }
  return true;
}

bool write_all(int fd, const void* data, size_t n) {
  return send(fd, data, n, MSG_NOSIGNAL) == static_cast<ssize_t>(n);
}

template <typename T>
bool respond(int fd, uint32_t command_id, typename T::Status status) {
  using Message = typename T::template Message<typename T::Response>;
  const Message message(typename T::Header(T::kCommand, command_id, sizeof(Message)), typename T::Response(status));
  return write_all(fd, &message, sizeof(message));
}

// A request's payload as its type (packed, copied out of the byte buffer).
template <typename T>
typename T::Request request_from(const std::array<uint8_t, 4096>& buffer) {
  typename T::template Message<typename T::Request> message;
  std::memcpy(static_cast<void*>(&message), buffer.data(), sizeof(message));
  return message.getInstance();
}

timespec add_ns(timespec t, long ns) {
  t.tv_nsec += ns;
  while (t.tv_nsec >= 1000000000L) {
    t.tv_nsec -= 1000000000L;
    ++t.tv_sec;
  }
  return t;
}

long ns_between(const timespec& a, const timespec& b) {  // b - a
  return (b.tv_sec - a.tv_sec) * 1000000000L + (b.tv_nsec - a.tv_nsec);
}

}  // namespace

FciRobotServer::FciRobotServer(const FciServerConfig& config) : config_(config) {
  commands_.reserve(config.max_commands);
  error_.reserve(256);
}

FciRobotServer::~FciRobotServer() { stop(); }

Status FciRobotServer::start() {
  listen_fd_ = socket(AF_INET, SOCK_STREAM, 0);
  if (listen_fd_ < 0) return Status::error("fci server: socket(): " + std::string(std::strerror(errno)));
  const int one = 1;
  setsockopt(listen_fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(ri::kCommandPort);
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (bind(listen_fd_, reinterpret_cast<const sockaddr*>(&address), sizeof(address)) != 0 ||
      listen(listen_fd_, 1) != 0) {
    const std::string why = std::strerror(errno);
    close(listen_fd_);
    listen_fd_ = -1;
    return Status::error("fci server: cannot listen on 127.0.0.1:" + std::to_string(ri::kCommandPort) + ": " + why);
  }
  thread_ = std::thread([this] { run(); });
  return Status::ok();
}

void FciRobotServer::stop() {
  stop_.store(true, std::memory_order_release);
  if (thread_.joinable()) thread_.join();
  if (listen_fd_ >= 0) close(listen_fd_);
  listen_fd_ = -1;
}

bool FciRobotServer::wait_for_disconnect(double seconds) const {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (!disconnected_.load(std::memory_order_acquire)) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

void FciRobotServer::run() noexcept {
  if (config_.realtime_priority > 0) {
    sched_param param{};
    param.sched_priority = config_.realtime_priority;
    pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);  // best effort, like the robot's own
  }
  auto fail = [this](const char* what) {
    if (error_.empty()) error_ = what;
  };
  int tcp = -1;
  while (!stop_.load(std::memory_order_acquire) && tcp < 0) {
    pollfd p{listen_fd_, POLLIN, 0};
    if (poll(&p, 1, 10) > 0) tcp = accept(listen_fd_, nullptr, nullptr);
  }
  if (tcp < 0) return;
  const int one = 1;
  setsockopt(tcp, IPPROTO_TCP, TCP_NODELAY, &one, sizeof(one));

  std::array<uint8_t, 4096> buffer{};
  ri::CommandHeader header{};
  auto read_request = [&]() -> bool {
    if (!read_exact(tcp, &header, sizeof(header))) return false;
    if (header.size < sizeof(header) || header.size > buffer.size()) {
      fail("fci server: a request with an impossible size");
      return false;
    }
    std::memcpy(buffer.data(), &header, sizeof(header));
    return read_exact(tcp, buffer.data() + sizeof(header), header.size - sizeof(header));
  };
  if (!read_request() || header.command != ri::Command::kConnect) {
    fail("fci server: the client did not send Connect first");
    close(tcp);
    disconnected_.store(true, std::memory_order_release);
    return;
  }
  const ri::Connect::Request connect_request = request_from<ri::Connect>(buffer);
  const uint16_t udp_port = connect_request.udp_port;
  respond<ri::Connect>(tcp, header.command_id, ri::Connect::Status::kSuccess);

  const int udp = socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in local{};
  local.sin_family = AF_INET;
  local.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  bind(udp, reinterpret_cast<const sockaddr*>(&local), sizeof(local));
  sockaddr_in client{};
  client.sin_family = AF_INET;
  client.sin_port = htons(udp_port);
  client.sin_addr.s_addr = htonl(INADDR_LOOPBACK);

  enum class Mode { kIdle, kMoving, kReflex, kSilent };
  Mode mode = Mode::kIdle;
  motion::CommandHistory history{config_.initial_q, {}, {}};
  int64_t motion_tick = 0;
  int carried = 0;
  uint32_t move_id = 0;
  uint64_t id = 0, last_sent_id = 0;
  std::array<uint8_t, 100> arrived{};
  arrived.fill(1);
  int arrived_index = 0, arrived_count = 100;
  auto note_arrival = [&](uint8_t got) {
    arrived_count += got - arrived[static_cast<size_t>(arrived_index)];
    arrived[static_cast<size_t>(arrived_index)] = got;
    arrived_index = (arrived_index + 1) % 100;
  };

  // One tick of the robot: the command answering the last state sent is
  // applied if it is here (it arrived before this tick's state goes out),
  // otherwise the last command is carried on.
  bool respond_finished = false, respond_reflex = false;
  auto motion_step = [&]() {
    ri::RobotCommand command{};
    ri::RobotCommand pending{};
    bool have = false;
    for (;;) {
      const ssize_t got = recv(udp, &command, sizeof(command), MSG_DONTWAIT);
      if (got != static_cast<ssize_t>(sizeof(command))) break;
      if (mode != Mode::kMoving) continue;
      if (command.message_id == last_sent_id && !have) {
        pending = command;
        have = true;
      } else {
        ++counters_.late_commands;
      }
    }

    if (mode == Mode::kMoving) {
      ++motion_tick;
      note_arrival(have ? 1 : 0);
      if (have) {
        ServerCommand record;
        record.state_id = pending.message_id;
        record.motion_tick = motion_tick;
        record.carried_before = carried;
        record.finished = pending.motion.motion_generation_finished;
        record.q_before = history.q;
        const motion::CommandHistory after = motion::next_history(pending.motion.q_c, history);
        for (int j = 0; j < kArmDof; ++j) {
          record.q_c[j] = pending.motion.q_c[static_cast<size_t>(j)];
          record.v[j] = after.dq[j];
          record.a[j] = after.ddq[j];
          record.j[j] = (after.ddq[j] - history.ddq[j]) / motion::kTickSeconds;
        }
        if (commands_.size() < commands_.capacity()) commands_.push_back(record);
        history = after;
        carried = 0;
        if (record.finished) {
          mode = Mode::kIdle;
          history = motion::CommandHistory{history.q, {}, {}};
          respond_finished = true;
        }
      } else {
        history = motion::extrapolate(history, 1);
        ++counters_.lost_ticks;
        ++carried;
      }
      if (mode == Mode::kMoving && motion_tick == config_.reflex_at_motion_tick) {
        mode = Mode::kReflex;
        history = motion::CommandHistory{history.q, {}, {}};
        respond_reflex = true;
      }
      if (mode == Mode::kMoving && motion_tick == config_.stop_states_at_motion_tick) mode = Mode::kSilent;
    }
  };

  timespec next{};
  clock_gettime(CLOCK_MONOTONIC, &next);
  bool connected = true;
  while (connected && !stop_.load(std::memory_order_acquire)) {
    ++id;
    bool respond_started = false;
    // 1. Requests.
    for (;;) {
      pollfd p{tcp, POLLIN, 0};
      if (poll(&p, 1, 0) <= 0) break;
      if (!read_request()) {
        connected = false;  // the client closed the connection (or sent garbage)
        break;
      }
      switch (header.command) {
        case ri::Command::kMove: {
          const ri::Move::Request move = request_from<ri::Move>(buffer);
          if (mode == Mode::kMoving || move.motion_generator_mode != ri::Move::MotionGeneratorMode::kJointPosition) {
            respond<ri::Move>(tcp, header.command_id, ri::Move::Status::kCommandNotPossibleRejected);
            fail("fci server: Move rejected (a motion running, or not a joint position motion)");
            break;
          }
          move_id = header.command_id;
          mode = Mode::kMoving;
          motion_tick = 0;
          carried = 0;
          history = motion::CommandHistory{history.q, {}, {}};
          ++counters_.motions;
          counters_.start_q = history.q;
          respond_started = true;  // after this tick's (moving) state
          break;
        }
        case ri::Command::kStopMove:
          ++counters_.stop_moves;
          respond<ri::StopMove>(tcp, header.command_id, ri::StopMove::Status::kSuccess);
          if (mode == Mode::kMoving || mode == Mode::kSilent) {
            respond<ri::Move>(tcp, move_id, ri::Move::Status::kAborted);
            if (mode == Mode::kMoving) mode = Mode::kIdle;
          }
          history = motion::CommandHistory{history.q, {}, {}};
          break;
        case ri::Command::kAutomaticErrorRecovery:
          ++counters_.recoveries;
          respond<ri::AutomaticErrorRecovery>(tcp, header.command_id, ri::AutomaticErrorRecovery::Status::kSuccess);
          if (mode == Mode::kReflex) mode = Mode::kIdle;
          break;
        default: {
          // A setter this robot does not model: accepted (status only).
          ++counters_.unexpected_requests;
          const ri::CommandHeader reply(header.command, header.command_id, sizeof(ri::CommandHeader) + 1);
          std::array<uint8_t, sizeof(ri::CommandHeader) + 1> bytes{};  // the header, then status 0 (kSuccess)
          std::memcpy(bytes.data(), &reply, sizeof(reply));
          write_all(tcp, bytes.data(), bytes.size());
          break;
        }
      }
    }
    if (!connected) break;

    if (!respond_started) motion_step();

    // 4. This tick's state.
    if (mode != Mode::kSilent) {
      ri::RobotState state{};
      state.message_id = id;
      for (int j = 0; j < kArmDof; ++j) {
        const auto k = static_cast<size_t>(j);
        state.q[k] = state.q_d[k] = history.q[j];
        state.dq[k] = state.dq_d[k] = history.dq[j];
        state.ddq_d[k] = history.ddq[j];
      }
      const Eigen::Matrix4d pose = robot::tcp_pose(config_.model, history.q).matrix();
      for (int c = 0; c < 4; ++c) {
        for (int r = 0; r < 4; ++r) state.O_T_EE[static_cast<size_t>(4 * c + r)] = pose(r, c);
      }
      state.control_command_success_rate = arrived_count / 100.0;
      switch (mode) {
        case Mode::kMoving:
          state.robot_mode = ri::RobotMode::kMove;
          state.motion_generator_mode = ri::MotionGeneratorMode::kJointPosition;
          state.controller_mode = ri::ControllerMode::kJointImpedance;
          break;
        case Mode::kReflex:
          state.robot_mode = ri::RobotMode::kReflex;
          state.motion_generator_mode = ri::MotionGeneratorMode::kIdle;
          state.controller_mode = ri::ControllerMode::kJointImpedance;
          state.reflex_reason[static_cast<size_t>(config_.reflex_error)] = true;
          break;
        default:
          state.robot_mode = ri::RobotMode::kIdle;
          state.motion_generator_mode = ri::MotionGeneratorMode::kIdle;
          state.controller_mode = ri::ControllerMode::kJointImpedance;
          break;
      }
      sendto(udp, &state, sizeof(state), 0, reinterpret_cast<const sockaddr*>(&client), sizeof(client));
      last_sent_id = id;
      ++counters_.states_sent;
    }
    // The Move answers follow the state that shows them (libfranka reads
    // the state after the answer and must find the new mode there).
    if (respond_started) respond<ri::Move>(tcp, move_id, ri::Move::Status::kMotionStarted);
    if (respond_finished) respond<ri::Move>(tcp, move_id, ri::Move::Status::kSuccess);
    if (respond_reflex) respond<ri::Move>(tcp, move_id, ri::Move::Status::kReflexAborted);
    respond_finished = respond_reflex = false;

    // 5. The next deadline. A server stalled past whole periods skips their
    // states (the robot's clock runs on, the ids advance); the command that
    // came in time is applied on the first of them, then it is carried on.
    next = add_ns(next, kPeriodNs);
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
    timespec now{};
    clock_gettime(CLOCK_MONOTONIC, &now);
    const long behind = ns_between(next, now) / kPeriodNs;
    for (long k = 0; k < behind; ++k) {
      ++id;
      next = add_ns(next, kPeriodNs);
      if (mode != Mode::kMoving) break;  // the motion ended in the stall: its answer goes with the next state
      motion_step();
    }
  }
  close(udp);
  close(tcp);
  counters_.client_disconnected = !connected;
  disconnected_.store(!connected, std::memory_order_release);
}

Status check_command_stream(robot::RobotModel model, const std::vector<ServerCommand>& commands,
                            const JointVector& start_q, const JointVector* goal) {
  auto where = [&commands](size_t i, int j) {
    return "command " + std::to_string(i) + " (answering state " + std::to_string(commands[i].state_id) + ", " +
           std::to_string(commands[i].carried_before) + " ticks carried on before it) joint " + std::to_string(j + 1) +
           ": ";
  };
  if (commands.empty()) return Status::error("no command received");
  // Rounding of the backward differences of ~1 rad positions over 1 ms
  // (~1e-13 rad/s, 1e-10 rad/s^2, 1e-7 rad/s^3): the loop's guard puts a
  // command exactly on a limit, which the differences may then exceed by that.
  constexpr double kVelocityRounding = 1e-9, kAccelerationRounding = 1e-6, kJerkRounding = 1e-3;
  auto number = [](double x) {
    char buffer[32];
    std::snprintf(buffer, sizeof(buffer), "%.9g", x);
    return std::string(buffer);
  };
  const motion::DerivativeLimits& limits = motion::derivative_limits(robot::franka_arm(model));
  for (int j = 0; j < kArmDof; ++j) {
    if (std::abs(commands[0].q_c[j] - start_q[j]) > 1e-12) {
      return Status::error(where(0, j) + std::to_string(commands[0].q_c[j]) + " is not the measured start " +
                           std::to_string(start_q[j]));
    }
  }
  for (size_t i = 0; i < commands.size(); ++i) {
    const ServerCommand& c = commands[i];
    const motion::VelocityBounds bounds = motion::velocity_bounds(robot::franka_arm(model), c.q_before);
    for (int j = 0; j < kArmDof; ++j) {
      if (!std::isfinite(c.q_c[j])) return Status::error(where(i, j) + "not finite");
      if (c.v[j] > bounds.upper[j] + kVelocityRounding || c.v[j] < bounds.lower[j] - kVelocityRounding) {
        return Status::error(where(i, j) + "velocity " + number(c.v[j]) + " outside [" + number(bounds.lower[j]) +
                             ", " + number(bounds.upper[j]) + "] rad/s");
      }
      if (std::abs(c.a[j]) > limits.acceleration[j] + kAccelerationRounding) {
        return Status::error(where(i, j) + "acceleration " + number(c.a[j]) + " over " +
                             number(limits.acceleration[j]) + " rad/s^2");
      }
      if (std::abs(c.j[j]) > limits.jerk[j] + kJerkRounding) {
        return Status::error(where(i, j) + "jerk " + number(c.j[j]) + " over " + number(limits.jerk[j]) +
                             " rad/s^3");
      }
    }
    if (c.finished && i + 1 != commands.size()) {
      return Status::error("command " + std::to_string(i) + " has motion_generation_finished but is not the last");
    }
  }
  if (goal != nullptr) {
    const ServerCommand& last = commands.back();
    if (!last.finished) return Status::error("the last command lacks motion_generation_finished");
    for (int j = 0; j < kArmDof; ++j) {
      if (std::abs(last.q_c[j] - (*goal)[j]) > 1e-9) {
        return Status::error(where(commands.size() - 1, j) + "last command " + std::to_string(last.q_c[j]) +
                             " is not the goal " + std::to_string((*goal)[j]));
      }
      if (last.v[j] != 0.0 || last.a[j] != 0.0) {
        return Status::error(where(commands.size() - 1, j) + "the last command moves: velocity " +
                             std::to_string(last.v[j]) + ", acceleration " + std::to_string(last.a[j]));
      }
    }
  }
  return Status::ok();
}

}  // namespace i2a::franka_test
