// The whole loop over libfranka: control::run_joint_move (ChunkPlanner +
// ControlLoop, as `i2a move` drives it) through targets/franka and
// franka::Robot::control against a simulated FCI that streams states at
// 1 kHz and tracks the commanded q (fci_robot_server.h). The model is the
// one of the libfranka version built against: Panda for 0.9.x, FR3 for
// 0.13.x. Checked on the commands the server received: the motion starts
// at the measured q, every command's finite differences are inside the
// model's libfranka limits (motion/joint_limits.h), motion_generation_finished
// is on the last command only, which is the goal at rest. A keypose goal
// with and without the collision check (a box off the path; a box on it
// refuses the path and nothing moves); a reflex mid-motion comes back as
// its libfranka name with the last ticks; a server that stops streaming is
// libfranka's UDP timeout (network_error) within seconds, no hang; the
// TickHandler (the loop's on_tick, inside libfranka's callback) allocates
// nothing during the motion, and what libfranka itself allocates per tick
// between two callbacks is measured and printed.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <future>
#include <memory>
#include <thread>
#include <vector>

#include <research_interface/robot/error.h>

#include "control/joint_move.h"
#include "control/safety_path_verifier.h"
#include "fci_robot_server.h"
#include "robot/franka_kinematics.h"
#include "robot/franka_model.h"
#include "safety/chunk_check.h"
#include "safety/scene.h"
#include "targets/franka/franka_target.h"
#include "tests/common/counting_allocator.h"
#include "tests/safety/safety_test_util.h"

namespace i2a::franka_test {
namespace {

using robot::JointVector;
namespace ri = research_interface::robot;

#if I2A_LIBFRANKA_FR3
constexpr robot::RobotModel kModel = robot::RobotModel::kFr3;
#else
constexpr robot::RobotModel kModel = robot::RobotModel::kPanda;
#endif

JointVector near_ready(double d0, double d1 = 0.0, double d3 = 0.0) {
  JointVector q = robot::kReadyPose;
  q[0] += d0;
  q[1] += d1;
  q[3] += d3;
  return q;
}

std::unique_ptr<targets::FrankaTarget> connect_local() {
  targets::FrankaConfig config;
  config.host = "127.0.0.1";
  config.model = kModel;
  config.rt = control::RtMode::kOff;
  config.with_gripper = false;
  std::unique_ptr<targets::FrankaTarget> target;
  const Status st = targets::FrankaTarget::connect(config, &target);
  EXPECT_TRUE(st.is_ok()) << st.message();
  return target;
}

control::JointMoveOptions move_options(const JointVector& goal) {
  control::JointMoveOptions options;
  options.goal = goal;
  options.rt = control::RtMode::kOff;  // libfranka still raises its own thread's priority where permitted
  options.timeout_s = 20.0;
  return options;
}

// Runs fn on its own thread; a run that outlives `seconds` is a hang: the
// test binary stops there instead of blocking ctest.
template <typename Fn>
auto bounded(Fn fn, double seconds) -> decltype(fn()) {
  std::packaged_task<decltype(fn())()> task(std::move(fn));
  auto result = task.get_future();
  std::thread runner(std::move(task));
  if (result.wait_for(std::chrono::duration<double>(seconds)) != std::future_status::ready) {
    std::fprintf(stderr, "FATAL: the motion did not return within %.0f s (a hang)\n", seconds);
    std::fflush(stderr);
    std::_Exit(1);
  }
  runner.join();
  return result.get();
}

void print_server(const char* what, const FciRobotServer& server) {
  const ServerCounters& c = server.counters();
  std::printf("[%s, %s] %zu commands, %lld states, %lld lost ticks, %lld late commands\n", what,
              robot::robot_model_name(kModel), server.commands().size(), static_cast<long long>(c.states_sent),
              static_cast<long long>(c.lost_ticks), static_cast<long long>(c.late_commands));
}

void expect_at_goal_inside_the_limits(const FciRobotServer& server, const control::JointMoveReport& r,
                                      const JointVector& start, const JointVector& goal) {
  std::printf("  loop: %lld ticks, %lld missed, %lld commands changed by the rate limiter\n",
              static_cast<long long>(r.ticks), static_cast<long long>(r.missed_ticks),
              static_cast<long long>(r.limit_interventions));
  ASSERT_TRUE(r.status.is_ok()) << r.status.message();
  EXPECT_EQ(r.error, targets::TargetError::kNone);
  EXPECT_EQ(server.counters().motions, 1);
  EXPECT_EQ(server.counters().start_q, start);
  EXPECT_EQ(r.start_q, start);  // the measured q, read over libfranka
  const Status stream = check_command_stream(kModel, server.commands(), start, &goal);
  EXPECT_TRUE(stream.is_ok()) << stream.message();
  EXPECT_GT(server.commands().size(), 200u);
  for (int j = 0; j < robot::kArmDof; ++j) EXPECT_NEAR(r.final_q[j], goal[j], 1e-9);
  EXPECT_EQ(r.brakes, 0);
  EXPECT_TRUE(server.error().empty()) << server.error();
}

TEST(FrankaJointMove, AKeyposeReachesTheGoalInsideTheLimits) {
  FciServerConfig config;
  config.model = kModel;
  FciRobotServer server(config);
  ASSERT_TRUE(server.start().is_ok());
  const JointVector goal = near_ready(0.4, -0.2, 0.3);
  control::JointMoveReport r;
  {
    std::unique_ptr<targets::FrankaTarget> target = connect_local();
    ASSERT_NE(target, nullptr);
    r = bounded([&] { return control::run_joint_move(*target, move_options(goal)); }, 60.0);
  }
  ASSERT_TRUE(server.wait_for_disconnect(5.0));
  server.stop();
  print_server("keypose", server);
  expect_at_goal_inside_the_limits(server, r, robot::kReadyPose, goal);
}

TEST(FrankaJointMove, AKeyposeWithTheCollisionCheckReachesTheGoalOrIsRefused) {
  const JointVector goal = near_ready(0.9);
  for (const bool blocked : {false, true}) {
    SCOPED_TRACE(blocked ? "a box on the path" : "a box off the path");
    FciServerConfig config;
    config.model = kModel;
    FciRobotServer server(config);
    ASSERT_TRUE(server.start().is_ok());
    // On the path: where the hand is when joint 1 has turned 0.6 rad of
    // the 0.9; off it: the other way round, where the arm never goes.
    std::vector<Eigen::Vector3d> cloud;
    const Eigen::Vector3d hand =
        (safety::rlbench_default_base() * robot::tcp_pose(kModel, near_ready(blocked ? 0.6 : -0.6))).translation();
    safety::testing::add_box(&cloud, hand, Eigen::Vector3d::Constant(0.04));
    control::JointMoveReport r;
    {
      std::unique_ptr<targets::FrankaTarget> target = connect_local();
      ASSERT_NE(target, nullptr);
      targets::RobotState state;
      ASSERT_EQ(target->read_once(&state), targets::TargetError::kNone);
      const safety::Scene scene =
          safety::Scene::build(cloud, state.q, robot::kMaxGripperOpening, safety::testing::test_scene_options()).value();
      safety::CheckOptions check_options;
      check_options.model = robot::franka_arm(kModel);
      safety::ChunkChecker checker = safety::ChunkChecker::create(scene, check_options).value();
      control::SafetyPathVerifier verifier(checker);
      control::JointMoveOptions options = move_options(goal);
      options.verifier = &verifier;
      r = bounded([&] { return control::run_joint_move(*target, options); }, 60.0);
    }
    ASSERT_TRUE(server.wait_for_disconnect(5.0));
    server.stop();
    print_server(blocked ? "refused" : "checked", server);
    if (blocked) {
      ASSERT_FALSE(r.status.is_ok());
      EXPECT_TRUE(r.rejected);
      EXPECT_NE(r.status.message().find("collision check: rejected"), std::string::npos) << r.status.message();
      // Nothing moved: the loop held the measured q (a motion ran, every
      // command the start) and the arm is where it was.
      EXPECT_EQ(r.final_q, robot::kReadyPose);
      for (const ServerCommand& c : server.commands()) ASSERT_EQ(c.q_c, robot::kReadyPose);
    } else {
      expect_at_goal_inside_the_limits(server, r, robot::kReadyPose, goal);
    }
  }
}

TEST(FrankaJointMove, AReflexMidMotionIsItsLibfrankaNameWithTheLastTicks) {
  FciServerConfig config;
  config.model = kModel;
  config.reflex_at_motion_tick = 400;
  config.reflex_error = static_cast<int>(ri::Error::kJointMotionGeneratorVelocityLimitsViolation);
  FciRobotServer server(config);
  ASSERT_TRUE(server.start().is_ok());
  control::JointMoveReport r;
  std::string libfranka_message;
  {
    std::unique_ptr<targets::FrankaTarget> target = connect_local();
    ASSERT_NE(target, nullptr);
    control::JointMoveOptions options = move_options(near_ready(0.8));
    options.report_ticks = 50;
    r = bounded([&] { return control::run_joint_move(*target, options); }, 60.0);
    libfranka_message = target->last_error_message();
  }
  ASSERT_TRUE(server.wait_for_disconnect(5.0));
  server.stop();
  print_server("reflex", server);
  ASSERT_FALSE(r.status.is_ok());
  EXPECT_EQ(r.error, targets::TargetError::kJointMotionGeneratorVelocityLimitsViolation);
  EXPECT_NE(r.status.message().find("joint_motion_generator_velocity_limits_violation"), std::string::npos)
      << r.status.message();
  EXPECT_NE(libfranka_message.find("reflex"), std::string::npos) << libfranka_message;
  EXPECT_EQ(server.counters().stop_moves, 1);  // libfranka cancels the aborted motion
  // The last ticks: 50, ending with the command the robot applied last (the
  // reflex came with the next state) or, if that one arrived late and was
  // lost, one or two after it.
  ASSERT_EQ(r.last_ticks.size(), 50u);
  ASSERT_FALSE(server.commands().empty());
  int from_end = -1;
  for (int k = 0; k < 50 && from_end < 0; ++k) {
    if (r.last_ticks[static_cast<size_t>(49 - k)].q_c == server.commands().back().q_c) from_end = k;
  }
  EXPECT_GE(from_end, 0) << "the robot's last command is not among the report's last ticks";
  EXPECT_LE(from_end, server.counters().late_commands > 0 ? 2 : 0);
  EXPECT_NE(r.last_ticks.back().q_c, robot::kReadyPose);  // it was moving
  // Up to the reflex, inside the limits.
  const Status stream = check_command_stream(kModel, server.commands(), robot::kReadyPose, nullptr);
  EXPECT_TRUE(stream.is_ok()) << stream.message();
}

TEST(FrankaJointMove, AServerThatStopsStreamingIsANetworkErrorWithinSeconds) {
  FciServerConfig config;
  config.model = kModel;
  config.stop_states_at_motion_tick = 400;
  FciRobotServer server(config);
  ASSERT_TRUE(server.start().is_ok());
  control::JointMoveReport r;
  std::string libfranka_message;
  const auto start = std::chrono::steady_clock::now();
  {
    std::unique_ptr<targets::FrankaTarget> target = connect_local();
    ASSERT_NE(target, nullptr);
    control::JointMoveOptions options = move_options(near_ready(0.8));
    options.report_ticks = 50;
    r = bounded([&] { return control::run_joint_move(*target, options); }, 30.0);
    libfranka_message = target->last_error_message();
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  server.stop();
  print_server("silent", server);
  std::printf("[silent] run_joint_move returned after %.2f s: %s (libfranka: %s)\n", seconds,
              r.status.message().c_str(), libfranka_message.c_str());
  ASSERT_FALSE(r.status.is_ok());
  EXPECT_EQ(r.error, targets::TargetError::kNetworkError);
  EXPECT_NE(r.status.message().find("network_error"), std::string::npos) << r.status.message();
  EXPECT_NE(libfranka_message.find("UDP receive: Timeout"), std::string::npos) << libfranka_message;
  EXPECT_LT(seconds, 15.0);  // libfranka's 1 s UDP timeout, twice (the motion, its cancel), and a read
  ASSERT_EQ(r.last_ticks.size(), 50u);
  EXPECT_FALSE(r.timed_out);
}

// Wraps the loop as libfranka's callback calls it: allocations inside
// on_tick, and between two calls (libfranka: send, receive, log), counted
// from the first tick that moves to the last. Other threads allocate
// nothing then (the server's record is reserved; run_joint_move's thread
// only beats the heartbeat and sleeps once the chunk runs).
class AllocationProbe final : public targets::TickHandler {
 public:
  explicit AllocationProbe(targets::TickHandler& inner) : inner_(inner) {}
  targets::JointCommand on_tick(const targets::RobotState& state, int elapsed) noexcept override {
    const long entry = g_allocations.load();
    if (counting_) between_.push_back(entry - last_exit_);
    const targets::JointCommand command = inner_.on_tick(state, elapsed);
    const long exit = g_allocations.load();
    if (counting_) inside_ += exit - entry;
    if (counting_) ++ticks_;
    if (!counting_ && command.q != state.q && !command.motion_finished) {
      counting_ = true;
      g_counting.store(true);
    }
    if (command.motion_finished && counting_) {
      counting_ = false;
      g_counting.store(false);
    }
    last_exit_ = g_allocations.load();
    return command;
  }
  long inside_ = 0;
  int64_t ticks_ = 0;
  std::vector<long> between_;  // reserved before the motion

 private:
  targets::TickHandler& inner_;
  bool counting_ = false;
  long last_exit_ = 0;
};

class ProbedTarget final : public targets::RobotTarget {
 public:
  ProbedTarget(targets::RobotTarget& inner, AllocationProbe*& probe) : inner_(inner), probe_(probe) {}
  const robot::ArmModel& model() const noexcept override { return inner_.model(); }
  targets::TargetError read_once(targets::RobotState* s) noexcept override { return inner_.read_once(s); }
  targets::TargetError run(targets::TickHandler& handler) noexcept override {
    probe_storage_ = std::make_unique<AllocationProbe>(handler);
    probe_storage_->between_.reserve(100000);
    probe_ = probe_storage_.get();
    return inner_.run(*probe_storage_);
  }
  targets::TargetError recover() noexcept override { return inner_.recover(); }
  targets::TargetError gripper(const targets::GripperCommand& c) noexcept override { return inner_.gripper(c); }

 private:
  targets::RobotTarget& inner_;
  AllocationProbe*& probe_;
  std::unique_ptr<AllocationProbe> probe_storage_;
};

TEST(FrankaJointMove, TheTickHandlerAllocatesNothingInsideLibfrankasCallback) {
  if (!I2A_COUNTING_ALLOCATOR) GTEST_SKIP() << "the counting allocator is off under sanitizers";
  FciServerConfig config;
  config.model = kModel;
  FciRobotServer server(config);
  ASSERT_TRUE(server.start().is_ok());
  const JointVector goal = near_ready(0.8, 0.0, 0.3);
  control::JointMoveReport r;
  AllocationProbe* probe = nullptr;
  int64_t ticks = 0;
  long inside = 0;
  std::vector<long> between;
  {
    std::unique_ptr<targets::FrankaTarget> target = connect_local();
    ASSERT_NE(target, nullptr);
    ProbedTarget probed(*target, probe);
    r = bounded([&] { return control::run_joint_move(probed, move_options(goal)); }, 60.0);
    ASSERT_NE(probe, nullptr);
    ticks = probe->ticks_;
    inside = probe->inside_;
    between = probe->between_;
  }
  g_counting.store(false);
  server.stop();
  ASSERT_TRUE(r.status.is_ok()) << r.status.message();
  EXPECT_GT(ticks, 300);
  EXPECT_EQ(inside, 0) << "allocations inside the TickHandler over " << ticks << " ticks";
  long total = 0, most = 0;
  int64_t ticks_with = 0;
  for (long n : between) {
    total += n;
    most = std::max(most, n);
    if (n > 0) ++ticks_with;
  }
  std::printf("[allocations, %s] inside on_tick: %ld over %lld ticks; libfranka between two callbacks: %ld in "
              "total, %lld of %zu gaps with any, at most %ld in one\n",
              robot::robot_model_name(kModel), inside, static_cast<long long>(ticks), total,
              static_cast<long long>(ticks_with), between.size(), most);
  RecordProperty("libfranka_allocations_between_ticks", static_cast<int>(total));
}

}  // namespace
}  // namespace i2a::franka_test
