// TickCapture: the demo's 1 kHz tick handler around control::ControlLoop.
// Each tick, on the real-time thread, with no allocation, lock or I/O:
//   1. forwards what the inference side asked since the last tick
//      (heartbeat, brake, finish: atomics) to the loop, and notes them in
//      the tick's flags (so a replay can ask at the same ticks);
//   2. runs the loop's tick;
//   3. takes the gripper commands the loop fired and steps the world
//      (world::WorldSim: gripper, grasp, release, contacts) with the
//      measured joint state;
//   4. writes the tick into a buffer sized at construction (the flight
//      recorder writes it to disk after the episode); ticks past the
//      capacity are counted, not written;
//   5. when the inference side asked for one, publishes a snapshot of the
//      world and the loop (lock-free mailbox) for the next observation.
// In replay (no world, `script` given) the flags come from the recorded
// ticks instead of the atomics.
#pragma once

#include <atomic>
#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Geometry>

#include "control/control_loop.h"
#include "control/latency_histogram.h"
#include "demo/flight_log.h"
#include "world/world_sim.h"

namespace i2a::demo {

// What the inference side needs of the world and the loop to observe.
struct WorldSnapshot {
  int64_t tick = -1;
  robot::JointVector q{};
  std::array<Eigen::Isometry3d, world::kMaxObjects> poses{};
  int held = -1;
  double opening = 0.0, gripper_target = 0.0;
  bool gripper_moving = false;
  uint64_t chunk_id = 0;   // trajectory followed (0: hold)
  uint8_t mode = 0;
  bool at_rest = false;    // the commanded velocity is zero
  uint8_t failure_kind = 0;
};

class TickCapture final : public targets::TickHandler {
 public:
  // world: null in replay. capacity: ticks kept (allocated here).
  TickCapture(control::ControlLoop& loop, world::WorldSim* world, double initial_gripper_target, size_t capacity);

  // --- inference side ---
  void heartbeat() noexcept { heartbeat_.fetch_add(1, std::memory_order_release); }
  void request_brake() noexcept { brake_.store(true, std::memory_order_release); }
  void request_finish() noexcept { finish_.store(true, std::memory_order_release); }
  // Asks for a snapshot at the next tick; poll take_snapshot() for it.
  void request_snapshot() noexcept { snapshot_requests_.fetch_add(1, std::memory_order_release); }
  bool take_snapshot(WorldSnapshot* out) noexcept;

  // --- replay: the recorded ticks whose flags are forwarded ---
  void set_script(std::span<const TickSample> recorded) noexcept { script_ = recorded; }

  // --- the real-time thread ---
  targets::JointCommand on_tick(const targets::RobotState& state, int elapsed) noexcept override;

  // --- after the motion ---
  std::span<const TickSample> ticks() const noexcept { return {samples_.data(), count_}; }
  int64_t dropped() const noexcept { return dropped_; }
  int64_t last_tick() const noexcept { return tick_; }
  const control::LatencyHistogram& work() const noexcept { return work_; }      // time per tick (loop + world + capture)
  const control::LatencyHistogram& wakeup() const noexcept { return wakeup_; }  // tick start after its deadline (paced runs)
  // The pacer's schedule (its start and period), for the wake-up latency.
  void set_schedule(int64_t start_ns, int64_t period_ns) noexcept {
    start_ns_ = start_ns;
    period_ns_ = period_ns;
  }

 private:
  control::ControlLoop& loop_;
  world::WorldSim* world_;
  std::vector<TickSample> samples_;
  size_t count_ = 0;
  int64_t dropped_ = 0;
  std::span<const TickSample> script_;
  bool started_ = false;
  int64_t tick_ = 0;
  double gripper_target_ = 0.0;
  std::atomic<uint64_t> heartbeat_{0};
  uint64_t seen_heartbeat_ = 0;
  std::atomic<bool> brake_{false}, finish_{false};
  bool finish_sent_ = false;
  std::atomic<uint64_t> snapshot_requests_{0};
  uint64_t served_requests_ = 0;
  control::SpscMailbox<WorldSnapshot, 2> snapshots_;
  control::LatencyHistogram work_, wakeup_;
  int64_t start_ns_ = 0, period_ns_ = 0;
};

}  // namespace i2a::demo
