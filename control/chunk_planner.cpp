#include "control/chunk_planner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>
#include <thread>

#include "motion/blend_start.h"
#include "robot/franka_model.h"

namespace i2a::control {

using robot::JointVector;
using robot::kArmDof;

namespace {

double distance2(const JointVector& a, const JointVector& b) {
  double d = 0.0;
  for (int j = 0; j < kArmDof; ++j) d += (a[j] - b[j]) * (a[j] - b[j]);
  return d;
}

// Squared distance from q to segment [a, b] and the segment parameter.
double segment_distance2(const JointVector& a, const JointVector& b, const JointVector& q, double* t) {
  double ab2 = 0.0, dot = 0.0;
  for (int j = 0; j < kArmDof; ++j) {
    ab2 += (b[j] - a[j]) * (b[j] - a[j]);
    dot += (q[j] - a[j]) * (b[j] - a[j]);
  }
  *t = ab2 > 0.0 ? std::clamp(dot / ab2, 0.0, 1.0) : 0.0;
  JointVector p;
  for (int j = 0; j < kArmDof; ++j) p[j] = a[j] + *t * (b[j] - a[j]);
  return distance2(p, q);
}

}  // namespace

int first_unpassed_waypoint(const JointVector& observed_q, std::span<const JointVector> waypoints, const JointVector& q) {
  int best = 0;
  double best_d = 1e300;
  for (size_t i = 0; i < waypoints.size(); ++i) {
    double t = 0.0;
    const double d = segment_distance2(i == 0 ? observed_q : waypoints[i - 1], waypoints[i], q, &t);
    // Closest point on segment i: waypoint i is still ahead unless the
    // closest point is its very end.
    if (d < best_d) {
      best_d = d;
      best = t >= 1.0 ? static_cast<int>(i) + 1 : static_cast<int>(i);
    }
  }
  return best;
}

const Chunk* ChunkPlanner::find(uint64_t id) const {
  for (const Chunk& c : history_) {
    if (c.id == id) return &c;
  }
  return nullptr;
}

double ChunkPlanner::opening_at_switch(const motion::PathTrajectory& base, const Chunk& actions, int64_t base_start_tick,
                                       int fired, double opening, int64_t switch_tick) {
  // The loop fires an action on the first tick whose s reaches it; the last
  // tick the base runs is switch_tick - 1.
  const double s_last = base.at(static_cast<double>(switch_tick - 1 - base_start_tick) * motion::kTickSeconds).s;
  for (int i = std::max(fired, 0); i < actions.gripper_count; ++i) {
    if (actions.gripper[i].at_s <= s_last) opening = gripper_opening_after(actions.gripper[i].command, opening);
  }
  return opening;
}

Status ChunkPlanner::build(const motion::TrajectorySample& start, double start_opening, uint64_t based_on,
                           int64_t switch_tick,
                           std::span<const JointVector> waypoints, int first_kept,
                           std::span<const std::pair<int, targets::GripperCommand>> gripper, Chunk* out) {
  // Skip waypoints on top of the start (a zero-length first segment).
  while (first_kept < static_cast<int>(waypoints.size()) &&
         distance2(waypoints[first_kept], start.q) < motion::JointPath::kMinKnotDistance * motion::JointPath::kMinKnotDistance * 4) {
    ++first_kept;
  }
  if (first_kept >= static_cast<int>(waypoints.size())) return Status::error("nothing left");
  const auto kept = waypoints.subspan(static_cast<size_t>(first_kept));
  motion::TimedStart timed;
  I2A_RETURN_IF_ERROR(motion::blend_start(start, kept.front(), &timed));
  motion::JointPath path;
  I2A_RETURN_IF_ERROR(path.build(timed.path, kept));
  // The whole path (not only its waypoints) inside the joint range.
  JointVector lower, upper;
  path.position_range(0.0, path.length(), &lower, &upper);
  const robot::ArmModel& range = config_.model;
  for (int j = 0; j < kArmDof; ++j) {
    if (lower[j] < range.lower[j] || upper[j] > range.upper[j]) {
      return Status::error("chunk: joint " + std::to_string(j + 1) + " would leave its range [" +
                           std::to_string(range.lower[j]) + ", " + std::to_string(range.upper[j]) + "] on the " +
                           range.name_cstr() + " (path spans [" +
                           std::to_string(lower[j]) + ", " + std::to_string(upper[j]) + "])");
    }
  }
  if (verifier_ != nullptr) {
    std::array<WaypointGripper, Chunk::kMaxGripperActions> events{};
    size_t count = 0;
    for (const auto& [index, command] : gripper) {
      if (count == events.size()) break;  // refused below
      events[count++] = WaypointGripper{std::max(index - first_kept, -1), command};
    }
    std::stable_sort(events.begin(), events.begin() + static_cast<std::ptrdiff_t>(count),
                     [](const WaypointGripper& a, const WaypointGripper& b) { return a.waypoint < b.waypoint; });
    I2A_RETURN_IF_ERROR(verifier_->verify(path, start_opening, std::span<const WaypointGripper>(events.data(), count))
                            .with_context("collision check: "));
  }
  I2A_RETURN_IF_ERROR(
      out->trajectory.plan(path, config_.model, timed.v0, timed.a0, config_.limit_scale, config_.speed_windows));
  out->based_on = based_on;
  out->switch_tick = switch_tick;
  out->gripper_count = 0;
  for (const auto& [index, command] : gripper) {
    if (out->gripper_count >= Chunk::kMaxGripperActions) {
      return Status::error("chunk: more than " + std::to_string(Chunk::kMaxGripperActions) + " gripper actions");
    }
    const int k = index - first_kept;
    out->gripper[out->gripper_count++] = GripperAction{k < 0 ? 0.0 : path.waypoint_s(k), command};
  }
  return Status::ok();
}

Status ChunkPlanner::submit(std::span<const JointVector> waypoints, int64_t observation_tick, const JointVector& observed_q,
                            SubmitResult* result, std::span<const std::pair<int, targets::GripperCommand>> gripper) {
  *result = SubmitResult{};
  if (waypoints.empty()) return Status::error("chunk: no waypoint");
  for (const auto& [index, command] : gripper) {
    if (index < 0 || index >= static_cast<int>(waypoints.size())) {
      return Status::error("chunk: gripper action at waypoint " + std::to_string(index) + " of " +
                           std::to_string(waypoints.size()));
    }
  }
  // Wait (not the loop: this thread) until the previous chunk is consumed.
  for (int64_t waited = 0; loop_.chunks().size() > 0; ++waited) {
    if (waited > config_.publish_timeout_ticks) return Status::error("chunk: the loop did not take the previous chunk");
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  const LoopStatus status = loop_.status();
  if (status.tick < 0) return Status::error("chunk: the loop has not started");
  if (status.mode == ControlMode::kBrake) return Status::error("chunk: the loop is braking (watchdog); retry at rest");
  Chunk* slot = loop_.chunks().begin_write();
  if (slot == nullptr) return Status::error("chunk: mailbox full");
  const int64_t switch_tick = status.tick + config_.lead_ticks;

  motion::TrajectorySample at_switch;
  const Chunk* base = status.active_id != 0 ? find(status.active_id) : nullptr;
  if (status.active_id != 0 && base == nullptr) {
    return Status::error("chunk: the loop runs chunk " + std::to_string(status.active_id) + ", unknown to the planner");
  }
  if (base != nullptr) {
    at_switch = base->trajectory.at(static_cast<double>(switch_tick - base->switch_tick) * motion::kTickSeconds);
  } else {
    at_switch.q = status.hold_q;
  }
  const double opening = base != nullptr ? opening_at_switch(base->trajectory, *base, base->switch_tick, status.gripper_fired,
                                                              status.gripper_opening, switch_tick)
                                         : status.gripper_opening;
  const int first_kept = first_unpassed_waypoint(observed_q, waypoints, at_switch.q);
  result->dropped_waypoints = first_kept;
  Status built = build(at_switch, opening, status.active_id, switch_tick, waypoints, first_kept, gripper, slot);
  result->blended = built.is_ok() && base != nullptr;
  if (!built.is_ok() && built.message() == "nothing left") return Status::ok();  // already there
  bool stop_first = false;
  if (!built.is_ok() && base != nullptr && built.message().rfind("collision check: ", 0) != 0) {
    // Cannot blend: the loop stops the running trajectory at the switch
    // tick (its quickest stop, computed here exactly as the loop will) and
    // the chunk starts at rest where the stop ends.
    motion::PathTrajectory braked = base->trajectory;
    braked.stop_from(static_cast<double>(switch_tick - base->switch_tick) * motion::kTickSeconds);
    const int64_t end_tick =
        base->switch_tick + static_cast<int64_t>(std::ceil(braked.duration() / motion::kTickSeconds)) + 1;
    motion::TrajectorySample at_end = braked.at(static_cast<double>(std::max(end_tick, switch_tick) - base->switch_tick) *
                                                motion::kTickSeconds);
    const int kept_at_end = first_unpassed_waypoint(observed_q, waypoints, at_end.q);
    const int64_t start_tick = std::max(end_tick, switch_tick);
    const double opening_at_end = opening_at_switch(braked, *base, base->switch_tick, status.gripper_fired,
                                                    status.gripper_opening, start_tick);
    built = build(at_end, opening_at_end, status.active_id, start_tick, waypoints, kept_at_end, gripper, slot);
    result->dropped_waypoints = kept_at_end;
    if (!built.is_ok() && built.message() == "nothing left") return Status::ok();
    stop_first = true;
  }
  slot->brake_tick = stop_first ? switch_tick : -1;
  if (!built.is_ok() && built.message().rfind("collision check: ", 0) == 0) {
    result->rejected = true;
    // The running path was checked; its quickest stop stays on it.
    if (config_.brake_on_rejection && base != nullptr) loop_.request_brake();
  }
  I2A_RETURN_IF_ERROR(built);
  slot->id = next_id_++;
  // Kept for the report; what was passed is found from the state, not from
  // a delay estimate (a slow first inference would skew one).
  slot->observation_tick = observation_tick;

  // Keep the copy of the chunk the loop runs: replace the oldest other one
  // (dropped chunks must not push the running one out).
  int victim = -1;
  for (int i = 0; i < kHistory; ++i) {
    if (history_[i].id == status.active_id && status.active_id != 0) continue;
    if (victim < 0 || history_[i].id < history_[victim].id) victim = i;
  }
  history_[victim] = *slot;
  result->id = slot->id;
  result->stop_first = stop_first;
  result->switch_tick = slot->switch_tick;
  loop_.chunks().publish();
  return Status::ok();
}

}  // namespace i2a::control
