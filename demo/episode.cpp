#include "demo/episode.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <memory>
#include <thread>

#include "common/build_id.h"
#include "control/chunk_planner.h"
#include "control/control_loop.h"
#include "control/monotonic_pacer.h"
#include "control/safety_path_verifier.h"
#include "demo/tick_capture.h"
#include "robot/franka_kinematics.h"
#include "robot/franka_model.h"
#include "safety/chunk_check.h"
#include "safety/inverse_kinematics.h"
#include "safety/scene.h"
#include "targets/sim/sim_target.h"
#include "world/instructions.h"
#include "world/policy_observation.h"
#include "world/world_sim.h"

namespace i2a::demo {
namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

Eigen::Isometry3d isometry(const goal::RigidTransform& t) {
  Eigen::Isometry3d m = Eigen::Isometry3d::Identity();
  m.linear() = t.R;
  m.translation() = t.t;
  return m;
}

// Copies the checked path for the flight log, then lets the collision
// check (control::SafetyPathVerifier) decide. The planner keeps one
// verifier for its life; the check's scene changes with every observation.
// The loop's clock in lockstep mode: a tick runs only when granted. The
// inference side tops the grant up only once the loop has run every tick
// granted so far, so at most one grant's ticks pass between two of its looks
// at the arm however slowly either thread runs (a sanitizer, a loaded
// machine): a chunk planned `lead_ticks` ahead is never stale.
class LockstepPacer final : public targets::TickPacer {
 public:
  void grant(int64_t n) noexcept { granted_.fetch_add(n, std::memory_order_release); }
  void grant_when_idle(int64_t n) noexcept {
    const int64_t done = done_.load(std::memory_order_acquire);
    if (done >= granted_.load(std::memory_order_relaxed)) granted_.store(done + n, std::memory_order_release);
  }
  int wait_next_tick() noexcept override {
    const int64_t done = done_.load(std::memory_order_relaxed);
    while (done >= granted_.load(std::memory_order_acquire)) std::this_thread::sleep_for(std::chrono::microseconds(50));
    done_.store(done + 1, std::memory_order_release);
    return 1;
  }

 private:
  std::atomic<int64_t> granted_{0};
  std::atomic<int64_t> done_{0};
};

class RecordingVerifier final : public control::PathVerifier {
 public:
  Status verify(const motion::JointPath& path, double start_opening, std::span<const control::WaypointGripper> gripper) override {
    path_ = path;
    have_path_ = true;
    if (check_ == nullptr) return Status::error("no collision check");
    const auto t0 = Clock::now();
    Status st = check_->verify(path, start_opening, gripper);
    check_ms_ = ms_since(t0);
    return st;
  }
  control::SafetyPathVerifier* check_ = nullptr;
  motion::JointPath path_;
  bool have_path_ = false;
  double check_ms_ = 0.0;
};

// A pose of the policy's output (x y z, quaternion in the policy's order,
// openness) in double; the quaternion as predicted, not normalised.
Eigen::Vector3d output_position(const float* p) {
  return {static_cast<double>(p[0]), static_cast<double>(p[1]), static_cast<double>(p[2])};
}
Eigen::Quaterniond output_rotation(const float* p, bool xyzw) {
  const auto at = [p](int i) { return static_cast<double>(p[i]); };
  return xyzw ? Eigen::Quaterniond(at(6), at(3), at(4), at(5)) : Eigen::Quaterniond(at(3), at(4), at(5), at(6));
}

}  // namespace

std::vector<Eigen::Isometry3d> grasp_regions(const robot::JointVector& q, double opening, std::span<const float> output, int64_t traj_len,
                                             bool xyzw, bool closes) {
  std::vector<Eigen::Isometry3d> regions;
  if (opening > 0.07) regions.push_back(robot::forward_kinematics(q, world::robot_base_pose()).tcp);
  if (closes && traj_len > 0) {
    const float* p = output.data() + 8 * (traj_len - 1);
    const Eigen::Quaterniond r = output_rotation(p, xyzw);
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    if (r.norm() > 1e-6) t.linear() = r.normalized().toRotationMatrix();
    t.translation() = output_position(p);
    regions.push_back(t);
  }
  return regions;
}

Result<safety::Scene> collision_scene(std::span<const float> pcd, int size, const robot::JointVector& q, double opening,
                                      std::span<const Eigen::Isometry3d> grasp, std::span<const uint32_t> held_pixels) {
  const size_t plane = static_cast<size_t>(size) * static_cast<size_t>(size);
  std::vector<Eigen::Isometry3d> inverse;
  for (const Eigen::Isometry3d& g : grasp) inverse.push_back(g.inverse());
  std::vector<uint8_t> in_hand(plane, 0);
  for (uint32_t i : held_pixels) in_hand[i] = 1;
  std::vector<Eigen::Vector3d> points, held;
  for (size_t i = 0; i < plane; ++i) {
    const Eigen::Vector3d p(static_cast<double>(pcd[i]), static_cast<double>(pcd[plane + i]), static_cast<double>(pcd[2 * plane + i]));
    if (p.x() == 0.0 && p.y() == 0.0 && p.z() == 0.0) continue;  // the ray hit nothing
    if (in_hand[i]) {
      // The held object's bottom band is left out of it and of the scene: a
      // lift starts with the object standing on the table, and its voxels
      // grown by the check's dilation and margin would touch the table plane
      // (and its own lowest points) by construction.
      if (p.z() >= world::Table{}.height + kHeldTableBand) held.push_back(p);
      continue;
    }
    bool between_fingers = false;
    for (const Eigen::Isometry3d& g : inverse) {
      const Eigen::Vector3d l = g * p;  // TCP frame: y across the pads, z the approach
      between_fingers = between_fingers || (std::abs(l.x()) <= kGraspRegion.x() && std::abs(l.y()) <= kGraspRegion.y() && std::abs(l.z()) <= kGraspRegion.z());
    }
    if (!between_fingers) points.push_back(p);
  }
  safety::SceneOptions scene_options;
  scene_options.base = world::robot_base_pose();
  scene_options.table_z = world::Table{}.height;
  if (!held.empty()) scene_options.held = safety::HeldObjectSource::kGiven;
  return safety::Scene::build(points, q, opening, scene_options, held);
}

Result<std::vector<robot::JointVector>> keypose_joints(std::span<const float> output, int64_t traj_len, bool xyzw,
                                                        const robot::JointVector& start, bool* open_at_end) {
  std::vector<robot::JointVector> waypoints;
  robot::JointVector seed = start;
  *open_at_end = true;
  for (int64_t i = 0; i < traj_len; ++i) {
    const float* p = output.data() + 8 * i;
    const Eigen::Quaterniond q = output_rotation(p, xyzw);
    if (!std::isfinite(q.norm()) || !(q.norm() > 1e-6)) {
      return Status::error("pose " + std::to_string(i) + " has a quaternion of norm " + std::to_string(q.norm()));
    }
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = q.normalized().toRotationMatrix();
    pose.translation() = output_position(p);
    const safety::IkResult ik = safety::solve_ik(robot::RobotModel::kPanda, world::robot_base_pose().inverse() * pose, seed);
    if (ik.outcome != safety::IkOutcome::kSolved) {
      return Status::error("pose " + std::to_string(i) + " (" + std::to_string(p[0]) + ", " + std::to_string(p[1]) + ", " +
                           std::to_string(p[2]) + ") has no IK solution");
    }
    waypoints.push_back(ik.q);
    seed = ik.q;
    *open_at_end = p[7] >= 0.5f;
  }
  return waypoints;
}

// The path as the flight log keeps it: length, q at every knot, q at 32
// evenly spaced s (bit-exact samples of the geometry the loop follows).
std::vector<double> path_samples(const motion::JointPath& path) {
  std::vector<double> out = {path.length()};
  const auto add = [&](const robot::JointVector& q) { out.insert(out.end(), q.begin(), q.end()); };
  add(path.start().q);
  for (int i = 0; i < path.waypoint_count(); ++i) add(path.waypoint(i));
  for (int i = 0; i <= 32; ++i) add(path.position(path.length() * i / 32.0));
  return out;
}

Result<EpisodeResult> run_episode(Policy* policy, const EpisodeOptions& options, const world::Renderer& policy_view,
                                  const world::Renderer& goal_view) {
  const auto t_start = Clock::now();
  if (policy == nullptr && !options.oracle) return Status::error("episode: no policy");
  EpisodeResult result;
  const robot::RobotModel model = robot::RobotModel::kPanda;
  Result<world::Scene> generated = world::generate_scene(options.scene_seed, options.scene_index);
  if (!generated.is_ok()) return generated.status();
  const world::Scene scene = generated.value();
  result.family = scene.task.family;
  Result<world::WorldSim> created = world::WorldSim::create(scene, robot::kReadyPose, robot::kMaxGripperOpening);
  if (!created.is_ok()) return created.status();
  world::WorldSim& world = created.value();

  // The imagined goal and T_obj through the goal stage, once per episode.
  const auto t_goal = Clock::now();
  const int n = policy != nullptr ? policy->shape().image_size : policy_view.size();
  if (policy_view.size() != n) return Status::error("episode: policy view of " + std::to_string(policy_view.size()) + " px, the policy reads " + std::to_string(n));
  world::ImaginedGoalOptions go = options.goal;
  go.policy_size = n;
  world::RenderedView initial = goal_view.make_view();
  const world::RobotDrawing drawing0 = world.drawing();
  goal_view.render(scene, &drawing0, &initial);
  Result<world::ImaginedGoal> imagined = world::make_imagined_goal(scene, initial, goal_view, go);
  if (!imagined.is_ok()) return imagined.status();
  Result<goal::GoalResult> estimated = world::estimate_goal(imagined.value(), go);
  if (!estimated.is_ok()) return estimated.status().with_context("goal stage: ");
  const goal::GoalResult& g = estimated.value();
  result.goal_stage_ms = ms_since(t_goal);
  const size_t plane = static_cast<size_t>(n) * static_cast<size_t>(n);
  std::vector<float> goal_rgb(3 * plane), goal_xyz(3 * plane);
  world::goal_planes(g.goal_image, n, goal_rgb, goal_xyz);
  result.goal_image_size = n;
  result.goal_rgb.assign(g.goal_image.rgb.data, g.goal_image.rgb.data + 3 * plane);
  result.image_size = goal_view.size();
  result.initial_rgb = initial.rgb;
  std::unique_ptr<OraclePolicy> oracle;
  if (options.oracle) {
    Result<world::ExpertPlan> plan = world::plan_expert(scene, isometry(g.t_obj_origin));
    if (!plan.is_ok()) return plan.status().with_context("oracle: ");
    oracle = std::make_unique<OraclePolicy>(plan.value(), n);
    policy = oracle.get();
  }
  const PolicyShape& shape = policy->shape();
  std::vector<float> gt(16);
  // The official convention (centroid) unless the policy's architecture
  // reads T_obj about the world origin (the goal anchors).
  const Eigen::Matrix4d t_obj = shape.t_obj_origin ? g.t_obj_origin.matrix() : g.t_obj.matrix();
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) gt[static_cast<size_t>(4 * r + c)] = static_cast<float>(t_obj(r, c));
  }
  const std::vector<float> instruction = world::instruction_embedding(scene.task.instruction_id());

  FlightLog& log = result.log;
  EpisodeRecord& er = log.episode;
  er.scene_source = "generated";
  er.scene_seed = options.scene_seed;
  er.scene_index = options.scene_index;
  er.policy_kind = policy->kind();
  if (auto* e = dynamic_cast<EnginePolicy*>(policy)) {
    er.policy_checksum = e->checksum();
    er.policy_path = e->path();
    er.threads = e->threads();
  }
  er.noise_seed = options.noise_seed;
  er.robot_model = static_cast<int32_t>(model);
  er.lead_ticks = options.lead_ticks;
  const control::LoopConfig loop_config{robot::franka_arm(model)};
  er.heartbeat_timeout_ticks = loop_config.heartbeat_timeout_ticks;
  er.rejoin_ticks = loop_config.rejoin_ticks;
  er.margin = options.margin;
  er.initial_q = robot::kReadyPose;
  er.initial_opening = robot::kMaxGripperOpening;
  er.period_ns = options.period_ns;
  er.goal_view_size = goal_view.size();
  er.recorded_by = build_id();

  // The 1 kHz side: loop, capture (world stepping, tick buffer), simulator.
  auto loop = std::make_unique<control::ControlLoop>(loop_config);
  const size_t capacity = static_cast<size_t>(options.max_motion_seconds * 1000.0);
  auto capture = std::make_unique<TickCapture>(*loop, &world, robot::kMaxGripperOpening, capacity);
  control::MonotonicPacer pacer(options.period_ns);
  targets::SimConfig sim_config;
  sim_config.model = robot::franka_arm(model);
  sim_config.initial_q = robot::kReadyPose;
  LockstepPacer lockstep;
  sim_config.pacer = options.lockstep ? static_cast<targets::TickPacer*>(&lockstep) : &pacer;
  sim_config.max_missed_ticks = options.max_missed_ticks;
  targets::SimTarget sim(sim_config);
  std::atomic<int> rt_state{0};  // 0 starting, 1 running, 2 ended
  targets::TargetError target_error = targets::TargetError::kNone;
  Status rt_status;
  const int cpus = static_cast<int>(std::max(1L, sysconf(_SC_NPROCESSORS_ONLN)));
  const int loop_cpu = options.loop_cpu >= 0 ? options.loop_cpu : cpus - 1;
  std::thread rt([&] {
    control::RtReport report;
    rt_status = control::setup_realtime(options.rt, loop_cpu, 80, &report);
    if (!rt_status.is_ok()) {
      rt_state.store(2);
      return;
    }
    rt_state.store(1);
    if (!options.lockstep) {
      capture->set_schedule(control::MonotonicPacer::now_ns(), options.period_ns);
      pacer.start();
    }
    target_error = sim.run(*capture);
    rt_state.store(2, std::memory_order_release);
  });

  RecordingVerifier verifier;
  control::PlannerConfig planner_config{robot::franka_arm(model)};
  planner_config.lead_ticks = options.lead_ticks;
  control::ChunkPlanner planner(*loop, planner_config, &verifier);
  world::RenderedView view = policy_view.make_view();
  std::vector<uint8_t> rgb_u8(3 * plane);
  std::vector<float> rgb(static_cast<size_t>(shape.ncam) * 3 * plane), pcd(rgb.size());
  std::vector<std::array<float, 8>> states;
  std::vector<float> output(static_cast<size_t>(shape.traj_len) * 8);

  // Waits (heartbeating) for a snapshot that `ready` accepts, in robot time.
  WorldSnapshot snap;
  const auto wait_for = [&](auto ready, int64_t from_tick) -> bool {
    for (;;) {
      capture->heartbeat();
      capture->request_snapshot();
      if (options.lockstep) lockstep.grant_when_idle(25);
      std::this_thread::sleep_for(std::chrono::microseconds(options.lockstep ? 200 : 500));
      if (rt_state.load(std::memory_order_acquire) == 2) return false;
      WorldSnapshot s;
      bool fresh = false;
      while (capture->take_snapshot(&s)) fresh = true;  // the newest one
      if (!fresh) continue;
      snap = s;
      if (ready(s)) return true;
      if (from_tick >= 0 && s.tick - from_tick > static_cast<int64_t>(options.settle_timeout_s * 1000.0)) return false;
    }
  };
  const auto end_with = [&](const std::string& outcome) { result.outcome = outcome; };

  uint64_t expected_id = 0;
  int64_t expected_switch = 0;
  bool ended = false;
  for (int k = 0; k < options.max_keyposes && !ended; ++k) {
    const bool settled = wait_for(
        [&](const WorldSnapshot& s) {
          if (s.gripper_moving || s.mode == static_cast<uint8_t>(control::ControlMode::kBrake)) return false;
          if (expected_id == 0) return s.tick >= 0;
          return s.chunk_id == expected_id && s.tick >= expected_switch + 2 && s.at_rest;
        },
        expected_id == 0 ? -1 : expected_switch);
    if (!settled) {
      end_with(rt_state.load(std::memory_order_acquire) == 2
                   ? "the loop stopped before keypose " + std::to_string(k) + " (simulator: " + targets::target_error_name(target_error) + ")"
                   : "chunk " + std::to_string(expected_id) + " did not finish");
      break;
    }
    // Observe.
    world::Scene now = scene;
    for (int o = 0; o < scene.object_count; ++o) now.objects[static_cast<size_t>(o)].pose = snap.poses[static_cast<size_t>(o)];
    world::RobotDrawing drawing;
    drawing.frames = robot::forward_kinematics(snap.q, world::robot_base_pose());
    drawing.opening = snap.opening;
    policy_view.render(now, &drawing, &view);
    world::rgb_planes(view, rgb_u8);
    world::engine_rgb(rgb_u8, std::span<float>(rgb).first(3 * plane));
    world::xyz_planes(view, std::span<float>(pcd).first(3 * plane));
    if (shape.ncam == 2) {
      std::copy(goal_rgb.begin(), goal_rgb.end(), rgb.begin() + static_cast<std::ptrdiff_t>(3 * plane));
      std::copy(goal_xyz.begin(), goal_xyz.end(), pcd.begin() + static_cast<std::ptrdiff_t>(3 * plane));
    }
    states.push_back(world::gripper_state(drawing.frames.tcp, snap.gripper_target));
    std::vector<float> history;
    for (int64_t j = 0; j < shape.nhist; ++j) {
      const int64_t i = std::max<int64_t>(0, static_cast<int64_t>(states.size()) - shape.nhist + j);
      history.insert(history.end(), states[static_cast<size_t>(i)].begin(), states[static_cast<size_t>(i)].end());
    }
    runtime::PolicyInputs inputs;
    inputs.rgb = runtime::TensorSpan::of(rgb, {1, shape.ncam, 3, n, n});
    inputs.pcd = runtime::TensorSpan::of(pcd, {1, shape.ncam, 3, n, n});
    if (shape.uses_instruction) inputs.instruction = runtime::TensorSpan::of(instruction, {1, shape.tokens, shape.dim});
    inputs.curr_gripper = runtime::TensorSpan::of(history, {1, shape.nhist, 8});
    if (shape.uses_t_obj) inputs.gt_matrix = runtime::TensorSpan::of(gt, {1, 4, 4});
    inputs.traj_len = shape.traj_len;

    InferenceRecord& ir = log.inferences.emplace_back();
    ir.k = k;
    ir.seed = inference_seed(options.noise_seed, k);
    ir.observation_tick = snap.tick;
    ir.observed_q = snap.q;
    ir.opening = snap.opening;
    ir.ncam = shape.ncam;
    ir.height = ir.width = n;
    ir.nhist = shape.nhist;
    ir.gripper_dim = 8;
    ir.traj_len = shape.traj_len;
    ir.rgb = rgb;
    ir.pcd = pcd;
    if (shape.uses_instruction) {
      ir.tokens = shape.tokens;
      ir.dim = shape.dim;
      ir.instruction = instruction;
    }
    ir.curr_gripper = history;
    // The object in the hand, as the front camera sees it (its id-image mask).
    if (snap.held >= 0) {
      for (size_t i = 0; i < plane; ++i) {
        if (view.id[i] == snap.held) ir.held_pixels.push_back(static_cast<uint32_t>(i));
      }
    }
    if (shape.uses_t_obj) ir.gt_matrix = gt;
    const Status predicted = policy->predict(PolicyObservation{k, &inputs}, ir.seed, output);
    const StageTiming timing = policy->last_timing();
    ir.encoder_ms = timing.encoder_ms;
    ir.denoise_ms = timing.denoise_ms;
    ir.total_ms = timing.total_ms;
    if (!predicted.is_ok()) {
      ir.ok = false;
      ir.error = predicted.message();
      ++result.inference_failures;
      capture->request_brake();
      end_with("inference " + std::to_string(k) + " failed: " + predicted.message());
      break;
    }
    ir.output = output;
    result.timings.push_back(timing);

    // IK of every predicted pose (safety/'s solver), seeded by the joints.
    CheckRecord& cr = log.checks.emplace_back();
    cr.k = k;
    bool open_at_end = true;
    Result<std::vector<robot::JointVector>> joints = keypose_joints(output, shape.traj_len, shape.quaternion_xyzw, snap.q, &open_at_end);
    const std::string unreachable = joints.is_ok() ? "" : joints.status().message();
    const std::vector<robot::JointVector> waypoints = joints.is_ok() ? joints.value() : std::vector<robot::JointVector>{};
    cr.waypoints = waypoints;
    if (!unreachable.empty()) {
      cr.accepted = false;
      cr.verdict = "unreachable: " + unreachable;
      ++result.chunks_rejected;
      capture->request_brake();
      end_with("chunk " + std::to_string(k) + " rejected: " + cr.verdict);
      break;
    }
    // The collision scene from the observation's world points.
    const std::vector<Eigen::Isometry3d> regions = grasp_regions(snap.q, snap.opening, output, shape.traj_len, shape.quaternion_xyzw, !open_at_end);
    Result<safety::Scene> check_scene = collision_scene(pcd, n, snap.q, snap.opening, regions, ir.held_pixels);
    if (!check_scene.is_ok()) return check_scene.status().with_context("collision scene: ");
    safety::CheckOptions check_options;
    check_options.model = robot::franka_arm(model);
    check_options.margin = options.margin;
    Result<safety::ChunkChecker> checker = safety::ChunkChecker::create(check_scene.value(), check_options);
    if (!checker.is_ok()) return checker.status();
    control::SafetyPathVerifier safety_verifier(checker.value());
    verifier.check_ = &safety_verifier;
    verifier.have_path_ = false;

    targets::GripperCommand command;
    command.kind = open_at_end ? targets::GripperCommand::Kind::kMove : targets::GripperCommand::Kind::kGrasp;
    command.width = open_at_end ? robot::kMaxGripperOpening : 0.0;
    const std::pair<int, targets::GripperCommand> actions[] = {{static_cast<int>(waypoints.size()) - 1, command}};
    ChunkRecord& ch = log.chunks.emplace_back();
    ch.k = k;
    ch.observation_tick = snap.tick;
    ch.observed_q = snap.q;
    ch.waypoints = waypoints;
    ch.gripper.push_back(GripperActionRecord{actions[0].first, static_cast<uint8_t>(command.kind), command.width});
    control::SubmitResult submitted;
    const Status st = planner.submit(waypoints, snap.tick, snap.q, &submitted, actions);
    verifier.check_ = nullptr;
    result.check_ms.push_back(verifier.check_ms_);
    cr.accepted = st.is_ok();
    cr.verdict = safety_verifier.paths_checked() > 0 ? safety::verdict_summary(safety_verifier.last_verdict()) : st.message();
    cr.states_checked = safety_verifier.paths_checked() > 0 ? safety_verifier.last_verdict().states_checked : 0;
    if (verifier.have_path_) ch.path = path_samples(verifier.path_);
    ch.ok = st.is_ok();
    ch.error = st.is_ok() ? "" : st.message();
    ch.id = submitted.id;
    ch.switch_tick = submitted.switch_tick;
    ch.blended = submitted.blended;
    ch.stop_first = submitted.stop_first;
    ch.dropped = submitted.dropped_waypoints;
    ch.status_tick = submitted.id != 0 ? submitted.switch_tick - options.lead_ticks : snap.tick;
    if (!st.is_ok()) {
      ++result.chunks_rejected;
      capture->request_brake();
      end_with("chunk " + std::to_string(k) + " rejected: " + st.message());
      ended = true;
      break;
    }
    ++result.chunks_accepted;
    if (submitted.id == 0) continue;  // the arm is already there
    expected_id = submitted.id;
    expected_switch = submitted.switch_tick;
    const int64_t stale_before = loop->counters().chunks_stale.load() + loop->counters().chunks_mismatched.load();
    // A chunk published after its switch tick is dropped by the loop as
    // stale: noted (the replay drops it too) and the keypose is planned again.
    if (!wait_for([&](const WorldSnapshot& s) { return s.tick > expected_switch + 1; }, expected_switch)) {
      end_with("the loop stopped while chunk " + std::to_string(expected_id) + " was due");
      break;
    }
    if (loop->counters().chunks_stale.load() + loop->counters().chunks_mismatched.load() != stale_before) {
      ch.stale = true;
      expected_id = 0;
      --k;
      states.pop_back();
      if (log.chunks.size() > 3 * static_cast<size_t>(options.max_keyposes)) {
        end_with("chunks kept arriving stale");
        break;
      }
    }
  }
  if (result.outcome.empty()) {
    // The last chunk: wait until it is done and the gripper has stopped.
    wait_for(
        [&](const WorldSnapshot& s) {
          return !s.gripper_moving && (expected_id == 0 || (s.chunk_id == expected_id && s.tick >= expected_switch + 2 && s.at_rest));
        },
        expected_switch);
  }
  capture->request_finish();
  // The loop finishes at rest; a braking arm comes to rest first.
  while (options.lockstep && rt_state.load(std::memory_order_acquire) != 2) {
    lockstep.grant(100);
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  rt.join();
  if (!rt_status.is_ok()) return rt_status.with_context("real-time set-up: ");
  result.target_error = target_error == targets::TargetError::kNone ? "" : targets::target_error_name(target_error);

  // The world's verdict.
  const world::Scene& final_scene = world.scene();
  const world::Object& action = final_scene.objects[static_cast<size_t>(final_scene.task.action)];
  result.final_error = world::pose_error(action, action.pose, final_scene.goal_pose());
  const bool clean = world.first_failure().kind == world::FailureKind::kNone;
  result.world_failure = world.first_failure().kind;
  result.success = result.outcome.empty() && clean && world.held() < 0 && world::is_success(result.final_error) && result.target_error.empty();
  if (result.outcome.empty()) {
    result.outcome = result.success ? "success"
                     : !result.target_error.empty() ? "simulator: " + result.target_error
                     : !clean ? "world: " + world::describe(world.first_failure())
                     : world.held() >= 0 ? "object still held"
                     : "object off its goal";
  }
  world::RenderedView final_view = goal_view.make_view();
  const world::RobotDrawing drawing_end = world.drawing();
  goal_view.render(final_scene, &drawing_end, &final_view);
  result.final_rgb = final_view.rgb;

  const std::span<const TickSample> ticks = capture->ticks();
  log.ticks.assign(ticks.begin(), ticks.end());
  result.wakeup = capture->wakeup();
  result.work = capture->work();
  result.pacer_p50_us = pacer.latency().percentile_us(0.5);
  result.pacer_p99_us = pacer.latency().percentile_us(0.99);
  result.pacer_max_us = static_cast<double>(pacer.latency().max_ns()) / 1000.0;
  result.overruns = loop->counters().overruns.load();
  result.missed_ticks = loop->counters().missed_ticks.load();
  result.limit_interventions = loop->counters().limit_interventions.load();
  EndRecord& end = log.end;
  end.completed = result.outcome == "success" || result.outcome == "object off its goal" || result.outcome == "object still held";
  end.success = result.success;
  end.outcome = result.outcome;
  end.position_error = result.final_error.position;
  end.angle_error = result.final_error.angle;
  end.failure = clean ? "" : world::describe(world.first_failure());
  end.ticks = capture->last_tick();
  end.dropped_ticks = capture->dropped();
  result.seconds = ms_since(t_start) / 1000.0;
  return result;
}

}  // namespace i2a::demo
