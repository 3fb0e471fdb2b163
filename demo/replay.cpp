#include "demo/replay.h"

#include <cstring>
#include <memory>

#include "control/chunk_planner.h"
#include "control/control_loop.h"
#include "control/safety_path_verifier.h"
#include "demo/episode.h"
#include "demo/policy.h"
#include "demo/tick_capture.h"
#include "robot/franka_model.h"
#include "safety/chunk_check.h"
#include "targets/sim/sim_target.h"
#include "world/expert.h"
#include "world/imagined_goal.h"

namespace i2a::demo {
namespace {

std::string num(double v) {
  char b[64];
  std::snprintf(b, sizeof(b), "%.17g", v);
  return b;
}

bool same(double a, double b) { return std::memcmp(&a, &b, sizeof(double)) == 0; }
bool same(float a, float b) { return std::memcmp(&a, &b, sizeof(float)) == 0; }

// First index where two arrays differ bitwise, -1 if none (size differences count).
template <typename T>
int64_t first_difference(const std::vector<T>& a, const std::vector<T>& b) {
  const size_t n = std::min(a.size(), b.size());
  for (size_t i = 0; i < n; ++i) {
    if (!same(a[i], b[i])) return static_cast<int64_t>(i);
  }
  return a.size() == b.size() ? -1 : static_cast<int64_t>(n);
}

int first_joint_difference(const robot::JointVector& a, const robot::JointVector& b) {
  for (int j = 0; j < robot::kArmDof; ++j) {
    if (!same(a[j], b[j])) return j;
  }
  return -1;
}

// The expert's plan of a generated scene as the episode made it.
Result<world::ExpertPlan> rebuild_oracle(const EpisodeRecord& e, int policy_size) {
  Result<world::Scene> scene = world::generate_scene(e.scene_seed, e.scene_index);
  if (!scene.is_ok()) return scene.status();
  Result<world::Renderer> goal_view = world::Renderer::create(e.goal_view_size);
  if (!goal_view.is_ok()) return goal_view.status();
  Result<world::WorldSim> w = world::WorldSim::create(scene.value(), e.initial_q, e.initial_opening);
  if (!w.is_ok()) return w.status();
  world::RenderedView initial = goal_view.value().make_view();
  const world::RobotDrawing d = w.value().drawing();
  goal_view.value().render(scene.value(), &d, &initial);
  world::ImaginedGoalOptions go;
  go.policy_size = policy_size;
  Result<world::ImaginedGoal> imagined = world::make_imagined_goal(scene.value(), initial, goal_view.value(), go);
  if (!imagined.is_ok()) return imagined.status();
  Result<goal::GoalResult> g = world::estimate_goal(imagined.value(), go);
  if (!g.is_ok()) return g.status();
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = g.value().t_obj_origin.R;
  t.translation() = g.value().t_obj_origin.t;
  return world::plan_expert(scene.value(), t);
}

// Plays the inference side in simulated time: before each tick it returns
// the recorded number of elapsed periods, and after the tick a chunk was
// planned on it submits that chunk again.
class ReplayPacer final : public targets::TickPacer {
 public:
  std::function<void(int64_t)> after_tick;
  const std::vector<TickSample>* ticks = nullptr;
  size_t next = 1;
  int wait_next_tick() noexcept override {
    if (after_tick) after_tick((*ticks)[next - 1].tick);
    if (next >= ticks->size()) return 1 << 20;  // past the record: the simulator stops (communication violation)
    return (*ticks)[next++].elapsed;
  }
};

}  // namespace

Result<ReplayReport> replay_flight_log(const FlightLog& log, const std::string& policy_path) {
  ReplayReport report;
  const EpisodeRecord& e = log.episode;
  const auto mismatch = [&](const std::string& what) {
    if (report.match) {
      report.match = false;
      report.first_mismatch = what;
    }
  };
  if (log.inferences.empty()) return Status::error("replay: the log holds no inference");
  const int size = static_cast<int>(log.inferences.front().height);

  std::unique_ptr<Policy> policy;
  if (e.policy_kind == "engine") {
    const std::string path = policy_path.empty() ? e.policy_path : policy_path;
    Result<uint64_t> sum = file_checksum(path);
    if (!sum.is_ok()) return sum.status().with_context("replay: policy: ");
    if (sum.value() != e.policy_checksum) {
      return Status::error("replay: policy '" + path + "' is not the recorded one (XXH64 " + std::to_string(sum.value()) + ", recorded " +
                           std::to_string(e.policy_checksum) + ")");
    }
    Result<std::unique_ptr<EnginePolicy>> p = EnginePolicy::load(path, e.threads);
    if (!p.is_ok()) return p.status();
    policy = std::move(p.value());
  } else if (e.policy_kind == "oracle") {
    Result<world::ExpertPlan> plan = rebuild_oracle(e, size);
    if (!plan.is_ok()) return plan.status().with_context("replay: oracle: ");
    policy = std::make_unique<OraclePolicy>(plan.value(), size);
  } else {
    return Status::error("replay: unknown policy kind '" + e.policy_kind + "' (expected engine or oracle)");
  }
  const bool xyzw = policy->shape().quaternion_xyzw;

  // 1. Inferences from their recorded inputs and seeds; the IK of each.
  std::vector<std::vector<robot::JointVector>> joints(log.inferences.size());
  for (size_t i = 0; i < log.inferences.size(); ++i) {
    const InferenceRecord& r = log.inferences[i];
    const std::string name = "inference record " + std::to_string(i) + " (keypose " + std::to_string(r.k) + ")";
    ++report.inferences;
    if (r.seed != inference_seed(e.noise_seed, r.k)) mismatch(name + ": seed " + std::to_string(r.seed) + " is not the episode's");
    runtime::PolicyInputs in;
    in.rgb = runtime::TensorSpan::of(r.rgb, {1, r.ncam, 3, r.height, r.width});
    in.pcd = runtime::TensorSpan::of(r.pcd, {1, r.ncam, 3, r.height, r.width});
    if (!r.instruction.empty()) in.instruction = runtime::TensorSpan::of(r.instruction, {1, r.tokens, r.dim});
    in.curr_gripper = runtime::TensorSpan::of(r.curr_gripper, {1, r.nhist, r.gripper_dim});
    if (!r.gt_matrix.empty()) in.gt_matrix = runtime::TensorSpan::of(r.gt_matrix, {1, 4, 4});
    in.traj_len = r.traj_len;
    std::vector<float> out(static_cast<size_t>(r.traj_len) * 8);
    const Status st = policy->predict(PolicyObservation{r.k, &in}, r.seed, out);
    if (st.is_ok() != r.ok) {
      mismatch(name + ": the inference " + (st.is_ok() ? "succeeds" : "fails (" + st.message() + ")") + ", recorded " +
               (r.ok ? "a success" : "a failure (" + r.error + ")"));
      continue;
    }
    if (!st.is_ok()) continue;
    if (const int64_t d = first_difference(out, r.output); d >= 0) {
      mismatch(name + ": output[" + std::to_string(d) + "] = " + (static_cast<size_t>(d) < out.size() ? num(static_cast<double>(out[static_cast<size_t>(d)])) : "-") +
               ", recorded " + (static_cast<size_t>(d) < r.output.size() ? num(static_cast<double>(r.output[static_cast<size_t>(d)])) : "-"));
    }
    bool open = true;
    Result<std::vector<robot::JointVector>> q = keypose_joints(r.output, r.traj_len, xyzw, r.observed_q, &open);
    if (q.is_ok()) joints[i] = q.value();
  }
  for (size_t i = 0; i < log.checks.size(); ++i) {
    const CheckRecord& c = log.checks[i];
    ++report.checks;
    // Check i belongs to the i-th successful inference (one check each).
    size_t inf = 0;
    for (size_t seen = 0; inf < log.inferences.size(); ++inf) {
      if (log.inferences[inf].ok && seen++ == i) break;
    }
    if (inf >= log.inferences.size() || log.inferences[inf].k != c.k) {
      mismatch("check record " + std::to_string(i) + ": no successful inference of keypose " + std::to_string(c.k) + " for it");
      continue;
    }
    const std::vector<robot::JointVector>& w = joints[inf];
    if (w.size() != c.waypoints.size()) {
      mismatch("check record " + std::to_string(i) + " (keypose " + std::to_string(c.k) + "): " + std::to_string(w.size()) +
               " IK waypoints, recorded " + std::to_string(c.waypoints.size()));
      continue;
    }
    for (size_t k = 0; k < w.size(); ++k) {
      if (const int j = first_joint_difference(w[k], c.waypoints[k]); j >= 0) {
        mismatch("check record " + std::to_string(i) + " (keypose " + std::to_string(c.k) + "): waypoint " + std::to_string(k) + " joint " +
                 std::to_string(j + 1) + " = " + num(w[k][j]) + ", recorded " + num(c.waypoints[k][j]));
        break;
      }
    }
  }

  // 2. The planner and the loop in simulated time.
  if (log.ticks.empty()) return report;
  const robot::RobotModel franka = static_cast<robot::RobotModel>(e.robot_model);
  control::LoopConfig loop_config{robot::franka_arm(franka)};
  loop_config.heartbeat_timeout_ticks = e.heartbeat_timeout_ticks;
  loop_config.rejoin_ticks = e.rejoin_ticks;
  loop_config.gripper_opening = e.initial_opening;
  auto loop = std::make_unique<control::ControlLoop>(loop_config);
  auto capture = std::make_unique<TickCapture>(*loop, nullptr, e.initial_opening, log.ticks.size() + 1);
  capture->set_script(log.ticks);
  control::PlannerConfig planner_config{loop_config.model};
  planner_config.lead_ticks = e.lead_ticks;
  planner_config.publish_timeout_ticks = 0;

  struct Verifier final : control::PathVerifier {
    Status verify(const motion::JointPath& path, double start_opening, std::span<const control::WaypointGripper> gripper) override {
      path_ = path;
      have_ = true;
      return check_ != nullptr ? check_->verify(path, start_opening, gripper) : Status::error("no collision check");
    }
    control::SafetyPathVerifier* check_ = nullptr;
    motion::JointPath path_;
    bool have_ = false;
  } verifier;
  control::ChunkPlanner planner(*loop, planner_config, &verifier);
  size_t next_chunk = 0;
  ReplayPacer pacer;
  pacer.ticks = &log.ticks;
  pacer.after_tick = [&](int64_t tick) {
    while (next_chunk < log.chunks.size() && log.chunks[next_chunk].status_tick <= tick) {
      const size_t ci = next_chunk++;
      const ChunkRecord& c = log.chunks[ci];
      const std::string name = "chunk record " + std::to_string(ci) + " (keypose " + std::to_string(c.k) + ")";
      ++report.chunks;
      if (c.status_tick != tick) {
        mismatch(name + ": planned at tick " + std::to_string(c.status_tick) + ", which the replay never ran (ticks jump over it)");
        continue;
      }
      size_t inf = 0;
      for (size_t j = 0; j < log.inferences.size(); ++j) {
        if (log.inferences[j].k == c.k && log.inferences[j].observation_tick == c.observation_tick) inf = j;
      }
      const InferenceRecord& r = log.inferences[inf];
      const bool closes = !c.gripper.empty() && c.gripper.back().kind == static_cast<uint8_t>(targets::GripperCommand::Kind::kGrasp);
      const std::vector<Eigen::Isometry3d> regions = grasp_regions(r.observed_q, r.opening, r.output, r.traj_len, xyzw, closes);
      Result<safety::Scene> scene = collision_scene(r.pcd, static_cast<int>(r.height), r.observed_q, r.opening, regions, r.held_pixels);
      if (!scene.is_ok()) {
        mismatch(name + ": collision scene: " + scene.status().message());
        continue;
      }
      safety::CheckOptions check_options;
      check_options.model = robot::franka_arm(franka);
      check_options.margin = e.margin;
      Result<safety::ChunkChecker> checker = safety::ChunkChecker::create(scene.value(), check_options);
      if (!checker.is_ok()) {
        mismatch(name + ": " + checker.status().message());
        continue;
      }
      control::SafetyPathVerifier check(checker.value());
      verifier.check_ = &check;
      verifier.have_ = false;
      std::vector<std::pair<int, targets::GripperCommand>> gripper;
      for (const GripperActionRecord& g : c.gripper) {
        targets::GripperCommand command;
        command.kind = static_cast<targets::GripperCommand::Kind>(g.kind);
        command.width = g.width;
        gripper.emplace_back(g.waypoint, command);
      }
      control::SubmitResult submitted;
      const Status st = planner.submit(joints[inf].empty() ? c.waypoints : joints[inf], c.observation_tick, c.observed_q, &submitted, gripper);
      verifier.check_ = nullptr;
      if (st.is_ok() != c.ok || (!st.is_ok() && st.message() != c.error)) {
        mismatch(name + ": submit " + (st.is_ok() ? "accepted" : "refused (" + st.message() + ")") + ", recorded " +
                 (c.ok ? "accepted" : "refused (" + c.error + ")"));
        continue;
      }
      if (submitted.id != c.id || submitted.switch_tick != c.switch_tick || submitted.blended != c.blended ||
          submitted.stop_first != c.stop_first || submitted.dropped_waypoints != c.dropped) {
        mismatch(name + ": chunk id " + std::to_string(submitted.id) + " switching at tick " + std::to_string(submitted.switch_tick) +
                 ", recorded id " + std::to_string(c.id) + " at tick " + std::to_string(c.switch_tick));
        continue;
      }
      if (verifier.have_) {
        const std::vector<double> samples = path_samples(verifier.path_);
        if (const int64_t d = first_difference(samples, c.path); d >= 0) {
          mismatch(name + ": checked path sample " + std::to_string(d) + " = " +
                   (static_cast<size_t>(d) < samples.size() ? num(samples[static_cast<size_t>(d)]) : "-") + ", recorded " +
                   (static_cast<size_t>(d) < c.path.size() ? num(c.path[static_cast<size_t>(d)]) : "-"));
        }
      }
      if (c.stale && submitted.id != 0 && loop->chunks().front() != nullptr) loop->chunks().pop();  // the live loop dropped it
    }
  };
  targets::SimConfig sim_config;
  sim_config.model = loop_config.model;
  sim_config.initial_q = e.initial_q;
  sim_config.pacer = &pacer;
  sim_config.gripper_initial_width = e.initial_opening;
  sim_config.max_missed_ticks = 1 << 30;  // the recorded elapsed periods decide; the live run ended where it ended
  targets::SimTarget sim(sim_config);
  const targets::TargetError error = sim.run(*capture);

  // 3. Every tick, exactly.
  const std::span<const TickSample> got = capture->ticks();
  report.ticks = static_cast<int64_t>(got.size());
  for (size_t i = 0; i < log.ticks.size() && report.match; ++i) {
    const TickSample& want = log.ticks[i];
    const std::string name = "tick record " + std::to_string(i) + " (tick " + std::to_string(want.tick) + ")";
    if (i >= got.size()) {
      mismatch(name + ": the replay ended after " + std::to_string(got.size()) + " ticks (" + targets::target_error_name(error) + ")");
      break;
    }
    const TickSample& t = got[i];
    if (t.tick != want.tick || t.elapsed != want.elapsed) {
      mismatch(name + ": replayed tick " + std::to_string(t.tick) + " (elapsed " + std::to_string(t.elapsed) + "), recorded elapsed " + std::to_string(want.elapsed));
    } else if (t.chunk_id != want.chunk_id || t.mode != want.mode || t.limited != want.limited) {
      mismatch(name + ": chunk " + std::to_string(t.chunk_id) + " mode " + std::to_string(t.mode) + " limited " + std::to_string(t.limited) +
               ", recorded chunk " + std::to_string(want.chunk_id) + " mode " + std::to_string(want.mode) + " limited " + std::to_string(want.limited));
    } else if (const int j = first_joint_difference(t.q_c, want.q_c); j >= 0) {
      mismatch(name + ": commanded joint " + std::to_string(j + 1) + " = " + num(t.q_c[j]) + ", recorded " + num(want.q_c[j]));
    } else if (const int m = first_joint_difference(t.q, want.q); m >= 0) {
      mismatch(name + ": measured joint " + std::to_string(m + 1) + " = " + num(t.q[m]) + ", recorded " + num(want.q[m]));
    } else if (!same(t.gripper_target, want.gripper_target)) {
      mismatch(name + ": gripper target " + num(static_cast<double>(t.gripper_target)) + ", recorded " + num(static_cast<double>(want.gripper_target)));
    }
  }
  if (report.match && got.size() != log.ticks.size()) {
    mismatch("tick record " + std::to_string(log.ticks.size()) + ": the replay ran " + std::to_string(got.size()) + " ticks, the log has " +
             std::to_string(log.ticks.size()));
  }
  return report;
}

}  // namespace i2a::demo
