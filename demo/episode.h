// One episode of the demo: a scene, its imagined goal and T_obj through the
// goal stage, the policy, each chunk collision-checked, the planner and the
// 1 kHz loop driving the simulated Franka (its own thread, paced by the
// monotonic pacer as i2a rt-bench does), the world stepped with the robot's
// state every tick, observed again when the chunk is done, up to a keypose
// limit; success by the world's rule (2 cm / 10 degrees).
//
// Per keypose k (the inference thread):
//   wait until the arm is at rest at the end of the last chunk and the
//   gripper has stopped (a world snapshot from the loop thread) -> render
//   the front camera at the policy's size (robot included) -> inputs as the
//   demonstrations hold them (world/policy_observation.h) -> inference
//   (seed inference_seed(noise_seed, k)) -> IK of each predicted pose
//   (safety/'s solver, seeded by the current joints) -> the collision scene
//   from the observation's world points -> the planner builds the path from
//   the loop's state and the collision check verifies that exact path with
//   its gripper command (control::SafetyPathVerifier) -> published.
// A failed inference, an unreachable pose or a rejected chunk: the arm is
// asked to brake (the watchdog's stop; it is at rest, so it holds) and the
// episode ends there with that outcome (no re-planning: the demo shows the
// refusal rather than hiding it).
// Every step is written to the episode's flight log (demo/flight_log.h).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/status.h"
#include "control/latency_histogram.h"
#include "control/realtime_setup.h"
#include "demo/flight_log.h"
#include "demo/policy.h"
#include "motion/joint_path.h"
#include "safety/scene.h"
#include "world/imagined_goal.h"
#include "world/renderer.h"

namespace i2a::demo {

struct EpisodeOptions {
  uint64_t scene_seed = 1000;
  uint64_t scene_index = 0;
  uint64_t noise_seed = 1;
  int max_keyposes = world::kKeyposeCount;
  int goal_view_size = 256;           // the initial view the goal stage reads
  double margin = 0.005;              // collision check margin (m)
  int64_t lead_ticks = 200;           // planner: switch this far after its status read
  int64_t period_ns = 1000000;        // the pacer's period: 1 kHz; shorter = faster than real time (tests)
  // Simulated time in lockstep with the inference side (tests, loaded
  // machines): the loop advances only by the ticks the inference thread
  // grants while it waits for the arm, none while it infers or checks, so
  // no tick is ever missed and the timing does not depend on the load.
  bool lockstep = false;
  int max_missed_ticks = 20;          // the simulator's (FCI's) limit of consecutive missed ticks
  control::RtMode rt = control::RtMode::kTry;
  int loop_cpu = -1;                  // -1: the last CPU
  double max_motion_seconds = 120.0;  // tick buffer capacity (ticks past it are counted, not kept)
  double settle_timeout_s = 60.0;     // robot-time wait for a chunk to finish
  bool oracle = false;                // the expert's keyposes instead of `policy`
  world::ImaginedGoalOptions goal;    // policy_size is set from the policy
};

struct EpisodeResult {
  FlightLog log;
  bool success = false;
  std::string outcome;                // "success", "object off its goal", "chunk rejected: ...", ...
  world::PoseError final_error;
  world::FailureKind world_failure = world::FailureKind::kNone;  // the world's first failure, if any
  world::TaskFamily family = world::TaskFamily::kOnTop;
  int chunks_accepted = 0, chunks_rejected = 0, inference_failures = 0;
  std::vector<StageTiming> timings;   // per inference
  std::vector<double> check_ms;       // per collision check (planner submit)
  control::LatencyHistogram wakeup;   // the loop's wake-up latency (tick start after its deadline)
  control::LatencyHistogram work;     // the loop's own work per tick (loop, world step, capture)
  double pacer_p50_us = 0, pacer_p99_us = 0, pacer_max_us = 0;  // the pacer's own wake-up figures
  int64_t overruns = 0, missed_ticks = 0, limit_interventions = 0;
  std::string target_error;           // the simulator's error, "" if none
  // Images (RGB, size x size x 3): initial view, imagined goal (the goal
  // stage's goal camera), final view.
  int image_size = 0, goal_image_size = 0;
  std::vector<uint8_t> initial_rgb, goal_rgb, final_rgb;
  double goal_stage_ms = 0.0, seconds = 0.0;
};

// The checked path as the flight log keeps it: length, q at the start and
// every knot, q at 33 evenly spaced s.
std::vector<double> path_samples(const motion::JointPath& path);

// The collision check's scene of an observation: the front camera's world
// points (pcd plane 0; 0 = nothing hit), the arm's state when it was taken,
// without the points between the open fingers at the given TCP poses
// (kGraspRegion half-extents in the TCP frame): the object a closing chunk
// grasps, and the one the open fingers have just released. Reason: the
// hand's second capsule in franka_description (hand z 0.10, along y) stands
// for the open fingers' sweep and intersects every object between them; the
// world models the fingers by their boxes (docs/world.md, Contacts) and the
// check allows that capsule against a held object, but an object about to
// be grasped or just released is scene points, which that capsule would
// always hit. The finger boxes still meet every point outside the region.
inline const Eigen::Vector3d kGraspRegion(0.035, 0.035, 0.03);
inline constexpr double kHeldTableBand = 0.015;  // metres above the table not counted as the held object
std::vector<Eigen::Isometry3d> grasp_regions(const robot::JointVector& q, double opening, std::span<const float> output, int64_t traj_len,
                                             bool xyzw, bool closes);
// held_pixels: the object in the hand (its front-camera mask), given to the
// check as the held object (else the check finds it between the fingers).
Result<safety::Scene> collision_scene(std::span<const float> pcd, int size, const robot::JointVector& q, double opening,
                                      std::span<const Eigen::Isometry3d> grasp, std::span<const uint32_t> held_pixels);

// Joint waypoints of the predicted poses (traj_len x 8: xyz, quaternion in
// the policy's order, openness) by safety/'s IK, each seeded by the one
// before (the first by `start`); open_at_end: the last pose's openness >= 0.5.
Result<std::vector<robot::JointVector>> keypose_joints(std::span<const float> output, int64_t traj_len, bool xyzw,
                                                        const robot::JointVector& start, bool* open_at_end);

// policy: null with options.oracle (the expert's plan on the goal stage's
// T_obj). The renderers: of the policy's image size and of goal_view_size.
Result<EpisodeResult> run_episode(Policy* policy, const EpisodeOptions& options, const world::Renderer& policy_view,
                                  const world::Renderer& goal_view);

}  // namespace i2a::demo
