#include "control/control_loop.h"

#include <algorithm>
#include <cmath>

namespace i2a::control {

using robot::JointVector;
using robot::all_finite;
using robot::kArmDof;

namespace {
// The robot's q_d differs from the loop's own model by more than rounding:
// the robot did not apply the command. The targets copy the command's
// doubles (the simulator and the FCI bit for bit), so the two agree exactly
// otherwise. A drop during a phase of constant acceleration goes unseen:
// the robot then carries on exactly what the loop sent, so nothing differs.
constexpr double kDroppedCommandTolerance = 1e-12;
}  // namespace

double gripper_opening_after(const targets::GripperCommand& command, double opening) noexcept {
  using Kind = targets::GripperCommand::Kind;
  switch (command.kind) {
    case Kind::kMove:
    case Kind::kGrasp: return command.width;
    case Kind::kHoming: return robot::kMaxGripperOpening;
    case Kind::kNone:
    case Kind::kStop: break;
  }
  return opening;
}

// Seqlock without fences (TSan models only atomics): the writer marks the
// sequence odd, stores the fields with release, then marks it even with
// release; the reader loads the sequence and the fields with acquire and
// checks the sequence again. Reading any field of a newer write makes the
// second sequence load see that write's odd mark.
LoopStatus ControlLoop::status() const noexcept {
  LoopStatus out;
  for (;;) {
    const uint64_t before = status_seq_.load(std::memory_order_acquire);
    if (before & 1U) continue;
    out.tick = status_tick_.load(std::memory_order_acquire);
    out.active_id = status_id_.load(std::memory_order_acquire);
    out.active_start_tick = status_start_.load(std::memory_order_acquire);
    out.mode = static_cast<ControlMode>(status_mode_.load(std::memory_order_acquire));
    out.gripper_opening = status_gripper_opening_.load(std::memory_order_acquire);
    out.gripper_fired = status_gripper_fired_.load(std::memory_order_acquire);
    for (int j = 0; j < kArmDof; ++j) {
      out.hold_q[j] = status_hold_[j].load(std::memory_order_acquire);
      out.q[j] = status_q_[j].load(std::memory_order_acquire);
    }
    if (status_seq_.load(std::memory_order_relaxed) == before) return out;
  }
}

void ControlLoop::publish_status(const JointVector& measured) noexcept {
  const uint64_t seq = status_seq_.load(std::memory_order_relaxed);
  status_seq_.store(seq + 1, std::memory_order_relaxed);
  status_tick_.store(tick_, std::memory_order_release);
  status_id_.store(mode_ == ControlMode::kFollow ? active_id_ : 0, std::memory_order_release);
  status_start_.store(active_.switch_tick, std::memory_order_release);
  status_mode_.store(static_cast<uint8_t>(mode_), std::memory_order_release);
  status_gripper_opening_.store(gripper_opening_, std::memory_order_release);
  status_gripper_fired_.store(next_gripper_, std::memory_order_release);
  for (int j = 0; j < kArmDof; ++j) {
    status_hold_[j].store(hold_q_[j], std::memory_order_release);
    status_q_[j].store(measured[j], std::memory_order_release);
  }
  status_seq_.store(seq + 2, std::memory_order_release);
}

void ControlLoop::start_brake() noexcept {
  if (mode_ != ControlMode::kFollow) return;
  active_.trajectory.stop_from(static_cast<double>(tick_ - active_.switch_tick) * motion::kTickSeconds);
  mode_ = ControlMode::kBrake;
  counters_.brakes.fetch_add(1, std::memory_order_relaxed);
}

void ControlLoop::take_chunks() noexcept {
  while (const Chunk* chunk = chunks_.front()) {
    if (chunk->brake_tick >= 0 && braked_for_ != chunk->id) {
      if (chunk->brake_tick > tick_) return;
      const bool on_time = chunk->brake_tick == tick_;
      if (on_time && mode_ == ControlMode::kFollow && chunk->based_on == active_id_) {
        active_.trajectory.stop_from(static_cast<double>(tick_ - active_.switch_tick) * motion::kTickSeconds);
        braked_for_ = chunk->id;
      } else {
        (on_time ? counters_.chunks_mismatched : counters_.chunks_stale).fetch_add(1, std::memory_order_relaxed);
        counters_.last_consumed_id.store(chunk->id, std::memory_order_release);
        chunks_.pop();
        continue;
      }
    }
    if (chunk->switch_tick > tick_) return;  // its time has not come
    // Due now, or at a tick the gap of missed ticks just passed jumped
    // over: the chunk continues the trajectory at its switch tick (in
    // position, velocity and acceleration), so it is followed from there at
    // its own time and the carried-on command rejoins it, as it would have
    // rejoined the old path. Only a chunk whose tick passed before the last
    // tick that ran is stale.
    bool take = chunk->switch_tick > previous_tick_;
    if (!take) {
      counters_.chunks_stale.fetch_add(1, std::memory_order_relaxed);
      // Its stop-first brake ran: the running trajectory is no longer the
      // one the planner knows; come to rest and hold (as the watchdog does).
      if (braked_for_ == chunk->id && mode_ == ControlMode::kFollow) mode_ = ControlMode::kBrake;
    } else {
      const uint64_t base = mode_ == ControlMode::kFollow ? active_id_ : 0;
      // From rest the chunk must start exactly at the hold pose; while
      // following, from the trajectory it was planned on.
      take = mode_ != ControlMode::kBrake && chunk->based_on == base &&
             (base != 0 || chunk->trajectory.path().start().q == hold_q_);
      if (!take) counters_.chunks_mismatched.fetch_add(1, std::memory_order_relaxed);
    }
    if (take) {
      active_ = *chunk;
      active_id_ = chunk->id;
      mode_ = ControlMode::kFollow;
      next_gripper_ = 0;
      counters_.chunks_switched.fetch_add(1, std::memory_order_relaxed);
    }
    counters_.last_consumed_id.store(chunk->id, std::memory_order_release);
    chunks_.pop();
  }
}

// The correction starts at this tick (u = 0) with the given offsets from
// the path in position, velocity and acceleration, and fades to zero with
// both derivatives over rejoin_ticks: a quintic in u = ticks / rejoin_ticks.
void ControlLoop::seed_rejoin(const JointVector& e, const JointVector& de, const JointVector& dde) noexcept {
  const double T = static_cast<double>(config_.rejoin_ticks) * motion::kTickSeconds;
  for (int j = 0; j < kArmDof; ++j) {
    const double e0 = e[j], v0 = de[j] * T, a0 = dde[j] * T * T;
    rejoin_[j] = {e0, v0, 0.5 * a0, -10.0 * e0 - 6.0 * v0 - 1.5 * a0, 15.0 * e0 + 8.0 * v0 + 1.5 * a0,
                  -6.0 * e0 - 3.0 * v0 - 0.5 * a0};
  }
  rejoining_ = true;
  rejoin_start_ = tick_;
}

void ControlLoop::fire_gripper(double s) noexcept {
  while (next_gripper_ < active_.gripper_count && active_.gripper[next_gripper_].at_s <= s) {
    gripper_opening_ = gripper_opening_after(active_.gripper[next_gripper_].command, gripper_opening_);
    if (targets::GripperCommand* slot = gripper_.begin_write()) {
      *slot = active_.gripper[next_gripper_].command;
      gripper_.publish();
      counters_.gripper_actions.fetch_add(1, std::memory_order_relaxed);
    }
    ++next_gripper_;
  }
}

targets::JointCommand ControlLoop::on_tick(const targets::RobotState& state, int elapsed) noexcept {
  previous_tick_ = started_ ? tick_ : -1;
  if (!started_) {
    started_ = true;
    tick_ = 0;
    mode_ = ControlMode::kHold;
    hold_q_ = state.q;
    history_ = motion::CommandHistory{state.q, {}, {}};
    active_id_ = 0;
    seen_heartbeat_ = heartbeat_.load(std::memory_order_acquire);
    heartbeat_period_ = 0;
    periods_ = 0;
    gripper_opening_ = config_.gripper_opening;
    elapsed = 0;
  } else {
    if (elapsed < 1) elapsed = 1;
    periods_ += elapsed;
    if (elapsed > 1) {
      counters_.missed_ticks.fetch_add(elapsed - 1, std::memory_order_relaxed);
      counters_.overruns.fetch_add(1, std::memory_order_relaxed);
      if (elapsed - 1 > counters_.longest_stall_ticks.load(std::memory_order_relaxed)) {
        counters_.longest_stall_ticks.store(elapsed - 1, std::memory_order_relaxed);
      }
    }
  }
  counters_.ticks.fetch_add(1, std::memory_order_relaxed);
  // Ticks the loop's clock moves on. A robot that carries the last command
  // on moved over the gap: the clock counts every period and the command
  // rejoins the path below. One that holds stood still: the clock (and the
  // path with it) pauses, and the next command is the path's next tick.
  const int steps = config_.gaps == targets::GapBehaviour::kHolds && elapsed > 1 ? 1 : elapsed;
  tick_ += steps;  // 0 on the first tick

  // Watchdog.
  const uint64_t beat = heartbeat_.load(std::memory_order_acquire);
  if (beat != seen_heartbeat_) {
    seen_heartbeat_ = beat;
    heartbeat_period_ = periods_;
  }
  if (brake_requested_.exchange(false, std::memory_order_acq_rel) ||
      (mode_ == ControlMode::kFollow && periods_ - heartbeat_period_ > config_.heartbeat_timeout_ticks)) {
    start_brake();
  }

  take_chunks();

  JointVector q_c = hold_q_, dq_c{}, ddq_c{};
  if (mode_ != ControlMode::kHold) {
    const motion::TrajectorySample x =
        active_.trajectory.at(static_cast<double>(tick_ - active_.switch_tick) * motion::kTickSeconds);
    q_c = x.q;
    dq_c = x.dq;
    ddq_c = x.ddq;
    fire_gripper(x.s);
    if (x.finished && mode_ == ControlMode::kBrake) {
      mode_ = ControlMode::kHold;  // stopped: hold here; new chunks start from rest
      hold_q_ = x.q;
    } else if (x.finished) {
      hold_q_ = x.q;  // at rest at the end: a successor may start from it
    }
  }
  // What the robot holds now. The loop's own model: its last command,
  // carried on over missed ticks with constant acceleration. The robot's
  // state says what it really holds (q_d, dq_d, ddq_d: libfranka's
  // limitRate limits against exactly those); the two differ when a command
  // arrived too late and the robot dropped it, carrying the one before on.
  // The guard then checks against what the robot holds, not what the loop
  // believes it sent.
  // A state with non-finite desired values is not believed: the model stands.
  const motion::CommandHistory modelled = steps > 1 ? motion::extrapolate(history_, steps - 1) : history_;
  bool dropped = false;
  if (steps > 0 && all_finite(state.q_d) && all_finite(state.dq_d) && all_finite(state.ddq_d)) {
    history_ = motion::CommandHistory{state.q_d, state.dq_d, state.ddq_d};
    for (int j = 0; j < kArmDof; ++j) {
      if (std::abs(history_.q[j] - modelled.q[j]) > kDroppedCommandTolerance) dropped = true;
    }
    if (dropped) counters_.dropped_commands.fetch_add(1, std::memory_order_relaxed);
  } else {
    history_ = modelled;
  }
  // Missed ticks or a dropped command: start a correction from the
  // carried-on command.
  if ((steps > 1 || dropped) && config_.rejoin_ticks > 0) {
    const double dt = motion::kTickSeconds;
    JointVector e{}, de{}, dde{};
    for (int j = 0; j < kArmDof; ++j) {
      // This tick's command continuing the carried-on motion.
      const double v_next = history_.dq[j] + history_.ddq[j] * dt;
      e[j] = history_.q[j] + v_next * dt - q_c[j];
      de[j] = v_next - dq_c[j];
      dde[j] = history_.ddq[j] - ddq_c[j];
    }
    seed_rejoin(e, de, dde);
    counters_.rejoins.fetch_add(1, std::memory_order_relaxed);
  }
  const JointVector on_path = q_c;  // this tick's sample of what is followed, before any correction
  if (rejoining_) {
    const double u = static_cast<double>(tick_ - rejoin_start_) / static_cast<double>(config_.rejoin_ticks);
    if (u >= 1.0) {
      rejoining_ = false;
    } else {
      for (int j = 0; j < kArmDof; ++j) {
        const auto& c = rejoin_[j];
        q_c[j] += c[0] + u * (c[1] + u * (c[2] + u * (c[3] + u * (c[4] + u * c[5]))));
      }
    }
  }
  if (!all_finite(q_c)) {
    counters_.non_finite_commands.fetch_add(1, std::memory_order_relaxed);
    q_c = history_.q;
    start_brake();
  }
  // The guard checks this command against the carried-on one, one tick later.
  const JointVector limited = steps > 0 ? motion::limit_rate(config_.model, q_c, history_) : q_c;
  uint8_t was_limited = 0;
  for (int j = 0; j < kArmDof; ++j) {
    if (std::abs(limited[j] - q_c[j]) > 1e-12) was_limited = 1;
  }
  if (was_limited) counters_.limit_interventions.fetch_add(1, std::memory_order_relaxed);
  history_ = steps > 0 ? motion::next_history(limited, history_) : motion::CommandHistory{limited, {}, {}};
  // The guard held the command back (a correction or a plan asked for more
  // than the limits allow): from the command actually sent, plan the way
  // back again. Tracking the old target through the guard alone is not a
  // way back: its clamped jerk overshoots, and the trajectory may end while
  // the arm is still off it.
  if (was_limited && config_.rejoin_ticks > 0) {
    JointVector e{}, de{}, dde{};
    for (int j = 0; j < kArmDof; ++j) {
      e[j] = history_.q[j] - on_path[j];
      de[j] = history_.dq[j] - dq_c[j];
      dde[j] = history_.ddq[j] - ddq_c[j];
    }
    seed_rejoin(e, de, dde);
    counters_.rejoin_replans.fetch_add(1, std::memory_order_relaxed);
  }

  TickRecord record;
  record.tick = tick_;
  record.elapsed = elapsed;
  record.chunk_id = mode_ == ControlMode::kHold ? 0 : active_id_;
  record.mode = static_cast<uint8_t>(mode_);
  record.limited = was_limited;
  record.dropped = dropped ? 1 : 0;
  record.q = state.q;
  record.q_c = limited;
  record.dq_c = dq_c;
  log_.record(record);
  publish_status(state.q);

  targets::JointCommand command;
  command.q = limited;
  const bool at_end = mode_ == ControlMode::kHold ||
                      (mode_ == ControlMode::kFollow &&
                       static_cast<double>(tick_ - active_.switch_tick) * motion::kTickSeconds >= active_.trajectory.duration());
  // A motion ends with the command sent at rest (zero velocity and
  // acceleration: it repeats the last two) on the end of what is followed,
  // never while a correction still fades out or the guard holds it back.
  bool sent_at_rest = !rejoining_;
  for (int j = 0; j < kArmDof; ++j) sent_at_rest = sent_at_rest && history_.dq[j] == 0.0 && history_.ddq[j] == 0.0;
  command.motion_finished = at_end && sent_at_rest && finish_requested_.load(std::memory_order_acquire);
  return command;
}

}  // namespace i2a::control
