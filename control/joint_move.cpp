#include "control/joint_move.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <memory>
#include <string>
#include <thread>

#include "robot/franka_model.h"

namespace i2a::control {
namespace {

using Clock = std::chrono::steady_clock;

std::string joint_text(const robot::JointVector& q) {
  std::string out = "(";
  for (int j = 0; j < robot::kArmDof; ++j) {
    char buffer[32];
    std::snprintf(buffer, sizeof(buffer), "%s%.4f", j > 0 ? ", " : "", q[j]);
    out += buffer;
  }
  return out + ")";
}

Status check_goal(const robot::ArmModel& model, const robot::JointVector& goal) {
  const robot::ArmModel& range = model;
  for (int j = 0; j < robot::kArmDof; ++j) {
    if (!std::isfinite(goal[j])) return Status::error("goal: joint " + std::to_string(j + 1) + " is not finite");
    if (goal[j] < range.lower[j] || goal[j] > range.upper[j]) {
      return Status::error("goal: joint " + std::to_string(j + 1) + " = " + std::to_string(goal[j]) +
                           " outside the " + model.name_cstr() + " range [" +
                           std::to_string(range.lower[j]) + ", " + std::to_string(range.upper[j]) + "]");
    }
  }
  return Status::ok();
}

}  // namespace

JointMoveReport run_joint_move(targets::RobotTarget& target, const JointMoveOptions& options) {
  JointMoveReport report;
  const robot::ArmModel& model = target.model();
  targets::RobotState state;
  if (const targets::TargetError e = target.read_once(&state); e != targets::TargetError::kNone) {
    report.error = e;
    report.status = Status::error(std::string("reading the robot state: ") + targets::target_error_name(e));
    return report;
  }
  report.start_q = report.final_q = state.q;
  if (Status st = check_goal(model, options.goal); !st.is_ok()) {
    report.status = st;
    return report;
  }

  LoopConfig loop_config = loop_config_for(target);
  loop_config.gripper_opening = options.gripper_opening;
  // One keypose, no observation stream: the motion ends at rest on its own,
  // so no heartbeat watchdog (a starved calling thread must not brake it);
  // the timeout below brakes a motion that does not end.
  loop_config.heartbeat_timeout_ticks = static_cast<int64_t>(options.timeout_s * 1000.0) + 1000;
  auto loop = std::make_unique<ControlLoop>(loop_config);  // large (tick log): not on the stack
  PlannerConfig planner_config;
  planner_config.model = model;
  planner_config.lead_ticks = 200;  // not urgent: a slow planning thread must not miss the switch
  planner_config.speed_windows = options.speed_windows;
  ChunkPlanner planner(*loop, planner_config, options.verifier);

  std::atomic<int> phase{0};  // 1: running, -1: real-time set-up failed, 2: run() returned
  Status rt_status;
  targets::TargetError run_error = targets::TargetError::kNone;
  std::thread rt([&] {
    RtReport rt_report;
    rt_status = setup_realtime(options.rt, options.cpu, options.priority, &rt_report);
    if (!rt_status.is_ok()) {
      phase.store(-1, std::memory_order_release);
      return;
    }
    phase.store(1, std::memory_order_release);
    if (options.pacer != nullptr) options.pacer->start();
    run_error = target.run(*loop);
    phase.store(2, std::memory_order_release);
  });

  const auto deadline = Clock::now() + std::chrono::duration<double>(options.timeout_s);
  auto wait_for = [&](auto done) {
    while (!done() && phase.load(std::memory_order_acquire) != 2 && phase.load(std::memory_order_acquire) != -1 &&
           Clock::now() < deadline) {
      loop->heartbeat();
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return done();
  };
  Status plan_status;
  uint64_t id = 0;
  if (wait_for([&] { return loop->status().tick >= 0; })) {
    // A chunk whose switch tick the loop jumps over (missed ticks) is stale
    // and dropped; plan again from the newer state, a few times.
    for (int attempt = 0; attempt < 5; ++attempt) {
      const LoopStatus s = loop->status();
      SubmitResult result;
      plan_status = planner.submit(std::span<const robot::JointVector>(&options.goal, 1), s.tick, s.q, &result);
      report.rejected = result.rejected;
      id = result.id;
      if (!plan_status.is_ok() || id == 0) break;
      // Finish once the chunk runs (the loop finishes only at rest).
      wait_for([&] { return loop->counters().last_consumed_id.load(std::memory_order_acquire) >= id; });
      if (loop->counters().chunks_switched.load(std::memory_order_acquire) > 0) break;
    }
  }
  loop->request_finish();
  // Keep beating while the motion runs to its end; brake at the timeout.
  while (phase.load(std::memory_order_acquire) == 1 || phase.load(std::memory_order_acquire) == 0) {
    if (Clock::now() >= deadline && !report.timed_out) {
      report.timed_out = true;
      loop->request_brake();
    }
    loop->heartbeat();
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  rt.join();

  // After the stop: the report.
  const LoopCounters& counters = loop->counters();
  report.ticks = counters.ticks.load();
  report.missed_ticks = counters.missed_ticks.load();
  report.limit_interventions = counters.limit_interventions.load();
  report.brakes = counters.brakes.load();
  const TickLog& log = loop->log();
  const int keep = std::min(log.size(), std::max(options.report_ticks, 0));
  for (int i = log.size() - keep; i < log.size(); ++i) report.last_ticks.push_back(log.at(i));
  if (target.read_once(&state) == targets::TargetError::kNone) report.final_q = state.q;
  report.error = run_error;
  if (!rt_status.is_ok()) {
    report.status = Status::error("real-time set-up: " + rt_status.message());
  } else if (run_error != targets::TargetError::kNone) {
    report.status = Status::error(std::string("the robot stopped the motion: ") + targets::target_error_name(run_error));
  } else if (!plan_status.is_ok()) {
    report.status = plan_status;
  } else if (report.timed_out) {
    report.status = Status::error("the motion did not finish within " + std::to_string(options.timeout_s) +
                                  " s (braked)");
  } else if (counters.chunks_switched.load() == 0 && id != 0) {
    report.status = Status::error("the loop did not take the chunk (stale: the loop missed its switch tick)");
  } else {
    // The loop's last command is the goal (the measured q of a real arm
    // tracks it within the controller's tracking error).
    const robot::JointVector last = report.last_ticks.empty() ? report.start_q : report.last_ticks.back().q_c;
    double err = 0.0;
    for (int j = 0; j < robot::kArmDof; ++j) err = std::max(err, std::abs(last[j] - options.goal[j]));
    if (err > 1e-9) {
      report.status = Status::error("stopped at " + joint_text(last) + ", " + std::to_string(err) +
                                    " rad from the goal " + joint_text(options.goal));
    }
  }
  return report;
}

}  // namespace i2a::control
