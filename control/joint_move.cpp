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

Status check_goal(robot::RobotModel model, const robot::JointVector& goal) {
  const robot::JointLimits& range = robot::joint_limits(model);
  for (int j = 0; j < robot::kArmDof; ++j) {
    if (!std::isfinite(goal[j])) return Status::error("goal: joint " + std::to_string(j + 1) + " is not finite");
    if (goal[j] < range.lower[j] || goal[j] > range.upper[j]) {
      return Status::error("goal: joint " + std::to_string(j + 1) + " = " + std::to_string(goal[j]) +
                           " outside the " + robot::robot_model_name(model) + " range [" +
                           std::to_string(range.lower[j]) + ", " + std::to_string(range.upper[j]) + "]");
    }
  }
  return Status::ok();
}

}  // namespace

JointMoveReport run_joint_move(targets::RobotTarget& target, const JointMoveOptions& options) {
  JointMoveReport report;
  const robot::RobotModel model = target.model();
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

  LoopConfig loop_config;
  loop_config.model = model;
  loop_config.gripper_opening = options.gripper_opening;
  auto loop = std::make_unique<ControlLoop>(loop_config);  // large (tick log): not on the stack
  ChunkPlanner planner(*loop, PlannerConfig{model}, options.verifier);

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
    const LoopStatus s = loop->status();
    SubmitResult result;
    plan_status = planner.submit(std::span<const robot::JointVector>(&options.goal, 1), s.tick, s.q, &result);
    report.rejected = result.rejected;
    id = result.id;
    if (plan_status.is_ok() && id != 0) {
      // Finish once the chunk runs (the loop finishes only at rest).
      wait_for([&] { return loop->counters().last_consumed_id.load(std::memory_order_acquire) >= id; });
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
    double err = 0.0;
    for (int j = 0; j < robot::kArmDof; ++j) err = std::max(err, std::abs(report.final_q[j] - options.goal[j]));
    if (err > 1e-6) {
      report.status = Status::error("stopped at " + joint_text(report.final_q) + ", " + std::to_string(err) +
                                    " rad from the goal " + joint_text(options.goal));
    }
  }
  return report;
}

}  // namespace i2a::control
