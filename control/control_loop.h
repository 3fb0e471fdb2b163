// ControlLoop: the 1 kHz tick handler (targets/common/robot_target.h). It
// follows the active chunk's timed path, switches to a new chunk exactly
// at the chunk's switch tick, brakes on the watchdog, guards every command
// and records the tick.
//
// Each tick (on_tick, real-time: no allocation, lock, log, I/O or throw):
//   1. count the elapsed periods (missed ticks = overruns, longest stall)
//      and move the loop's clock on: by every period, or, on a robot that
//      holds its last command over a gap (LoopConfig::gaps), by one;
//   2. watchdog: a brake request, or no heartbeat from the inference side
//      for heartbeat_timeout_ticks while moving, replaces the rest of the
//      motion by the quickest stop on the same path inside the limits;
//   3. take a chunk from the mailbox whose switch tick is now (or fell in
//      the gap of missed ticks just passed) and which starts from the
//      trajectory being followed (chunk.h); drop a chunk whose tick passed
//      before the last tick that ran (stale) or whose base is not what runs;
//   4. command q(s(t)) of the active trajectory (the hold pose at rest);
//      take what the robot holds from its state (q_d, dq_d, ddq_d, as
//      libfranka's limitRate does); after missed ticks (the controller
//      carried the last command on with constant acceleration) or a
//      command the robot dropped as late, add a correction that starts where that
//      carried-on command is, in position, velocity and acceleration, and
//      fades to zero over rejoin_ticks (a quintic), so the arm rejoins the
//      checked path without a step;
//      refuse a non-finite command (hold the last one and brake); pass it
//      through libfranka's rate limiter (motion/rate_limit.h), counting
//      any change as a limit intervention; after a change, plan the
//      correction again from the command actually sent (the same quintic),
//      so the arm returns to the path instead of trailing it;
//   5. fire the gripper actions the path has passed (into a mailbox the
//      non-real-time gripper thread drains);
//   6. record the tick in the TickLog and publish the loop's status for
//      the planner (a seqlock of atomics).
// A motion finishes (motion_finished, once requested) only at the end of
// what is followed with the command sent at rest on it: no correction
// left, zero velocity and acceleration (the command repeats).
// After a stop, the caller writes the TickLog (error report).
#pragma once

#include <array>
#include <atomic>
#include <cstdint>

#include "control/chunk.h"
#include "control/spsc_mailbox.h"
#include "control/tick_log.h"
#include "motion/rate_limit.h"
#include "robot/franka_model.h"
#include "targets/common/robot_target.h"

namespace i2a::control {

enum class ControlMode : uint8_t { kHold = 0, kFollow = 1, kBrake = 2 };

struct LoopConfig {
  robot::ArmModel model = robot::panda_arm();
  int64_t heartbeat_timeout_ticks = 300;  // no heartbeat this long while moving: brake
  int64_t rejoin_ticks = 150;             // after missed ticks, back on the trajectory within this
  double gripper_opening = robot::kMaxGripperOpening;  // m, the fingers' opening when the loop starts
  // How the robot bridges missed ticks (RobotTarget::gap_behaviour()). With
  // kHolds the loop's clock (tick, switch ticks, the trajectory's time)
  // counts only the ticks that ran: the robot stood still over the gap, so
  // the motion resumes where it stopped, one tick on, without a rejoin.
  // The watchdog keeps counting periods (real time) either way.
  targets::GapBehaviour gaps = targets::GapBehaviour::kCarriesOn;
};

// The loop's configuration for a target: its arm description and how it
// bridges missed ticks; the rest at the defaults.
inline LoopConfig loop_config_for(const targets::RobotTarget& target) {
  LoopConfig config;
  config.model = target.model();
  config.gaps = target.gap_behaviour();
  return config;
}

// What the loop runs, as the planner (another thread) reads it.
struct LoopStatus {
  int64_t tick = -1;  // -1: not started
  uint64_t active_id = 0;  // 0: holding at rest at hold_q (no trajectory to blend from)
  int64_t active_start_tick = 0;
  ControlMode mode = ControlMode::kHold;
  robot::JointVector hold_q{};
  robot::JointVector q{};  // measured at `tick` (the observation's joint state)
  // The opening the gripper commands fired so far leave (gripper_opening_after),
  // and how many of the active chunk's actions have fired.
  double gripper_opening = robot::kMaxGripperOpening;
  int gripper_fired = 0;
};

// Counters, written by the loop only (relaxed atomics, read anywhere).
struct LoopCounters {
  std::atomic<int64_t> ticks{0}, missed_ticks{0}, overruns{0}, longest_stall_ticks{0};
  std::atomic<int64_t> chunks_switched{0}, chunks_stale{0}, chunks_mismatched{0};
  std::atomic<int64_t> limit_interventions{0}, non_finite_commands{0}, brakes{0}, gripper_actions{0}, rejoins{0};
  // Ticks on which the guard changed the command and the way back to the
  // path was planned again from the command sent.
  std::atomic<int64_t> rejoin_replans{0};
  // Ticks whose state showed the robot holding something other than the
  // loop's last command (carried on over missed ticks): a command that
  // arrived too late and was dropped. The loop then limits against the
  // state's q_d, dq_d, ddq_d and rejoins the path from there.
  std::atomic<int64_t> dropped_commands{0};
  std::atomic<uint64_t> last_consumed_id{0};
};

class ControlLoop final : public targets::TickHandler {
 public:
  using ChunkMailbox = SpscMailbox<Chunk, 4>;
  using GripperMailbox = SpscMailbox<targets::GripperCommand, 16>;

  explicit ControlLoop(const LoopConfig& config) : config_(config) {}

  // --- inference side (one producer thread) ---
  ChunkMailbox& chunks() noexcept { return chunks_; }
  void heartbeat() noexcept { heartbeat_.fetch_add(1, std::memory_order_release); }
  void request_brake() noexcept { brake_requested_.store(true, std::memory_order_release); }
  void request_finish() noexcept { finish_requested_.store(true, std::memory_order_release); }
  LoopStatus status() const noexcept;  // consistent snapshot (seqlock)

  // --- gripper thread (one consumer) ---
  GripperMailbox& gripper_commands() noexcept { return gripper_; }

  // --- the real-time thread ---
  targets::JointCommand on_tick(const targets::RobotState& state, int elapsed) noexcept override;

  // --- after the motion ---
  const TickLog& log() const noexcept { return log_; }
  const LoopCounters& counters() const noexcept { return counters_; }
  const LoopConfig& config() const noexcept { return config_; }

 private:
  void take_chunks() noexcept;
  void start_brake() noexcept;
  void seed_rejoin(const robot::JointVector& e, const robot::JointVector& de, const robot::JointVector& dde) noexcept;
  void publish_status(const robot::JointVector& measured) noexcept;
  void fire_gripper(double s) noexcept;

  LoopConfig config_;
  ChunkMailbox chunks_;
  GripperMailbox gripper_;
  std::atomic<uint64_t> heartbeat_{0};
  std::atomic<bool> brake_requested_{false}, finish_requested_{false};

  // Loop-thread state.
  bool started_ = false;
  int64_t tick_ = 0;             // the loop's clock (LoopConfig::gaps)
  int64_t previous_tick_ = -1;  // the tick before this one (-1 on the first)
  int64_t periods_ = 0;         // 1 ms periods since the first tick, missed ones included
  ControlMode mode_ = ControlMode::kHold;
  Chunk active_;               // copy of the chunk being followed
  uint64_t active_id_ = 0;
  uint64_t braked_for_ = 0;  // chunk whose stop-first brake has been applied
  int next_gripper_ = 0;
  double gripper_opening_ = robot::kMaxGripperOpening;
  robot::JointVector hold_q_{};
  motion::CommandHistory history_;
  // Rejoining the trajectory after missed ticks: the correction's quintic
  // coefficients per joint (in u = ticks since / rejoin_ticks).
  bool rejoining_ = false;
  int64_t rejoin_start_ = 0;
  std::array<std::array<double, 6>, robot::kArmDof> rejoin_{};
  uint64_t seen_heartbeat_ = 0;
  int64_t heartbeat_period_ = 0;  // periods_ when the last new heartbeat was seen
  TickLog log_;
  LoopCounters counters_;

  // Seqlock of the published status: odd while the loop writes.
  std::atomic<uint64_t> status_seq_{0};
  std::atomic<int64_t> status_tick_{-1}, status_start_{0};
  std::atomic<uint64_t> status_id_{0};
  std::atomic<uint8_t> status_mode_{0};
  std::atomic<double> status_gripper_opening_{robot::kMaxGripperOpening};
  std::atomic<int> status_gripper_fired_{0};
  std::array<std::atomic<double>, robot::kArmDof> status_hold_{}, status_q_{};
};

}  // namespace i2a::control
