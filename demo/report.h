// The demo's report: the on-screen summary (its last line `success: K/N`),
// report.json, and PNG plots drawn with OpenCV (tick-latency histogram,
// per-stage latency bars, commanded vs followed joint paths, initial view /
// imagined goal / final view per episode).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/status.h"
#include "control/latency_histogram.h"
#include "demo/episode.h"

namespace i2a::demo {

struct EpisodeLine {
  uint64_t index = 0;
  std::string family, outcome, log;
  std::string ending;  // the outcome's class, for counting: "success", "world: grasp: turned too far", "chunk rejected: collision check", ...
  bool success = false;
  double position_error = 0, angle_error = 0, seconds = 0, goal_stage_ms = 0;
  int chunks_accepted = 0, chunks_rejected = 0;
  int64_t ticks = 0, overruns = 0, missed_ticks = 0, limit_interventions = 0;
  std::string target_error;
};

struct DemoReport {
  std::string policy, policy_kind, scene = "generated";
  uint64_t seed = 0;
  int threads = 1;
  std::vector<EpisodeLine> episodes;
  control::LatencyHistogram wakeup, work;          // every episode's ticks
  std::vector<double> encoder_ms, denoise_ms, inference_ms, check_ms, goal_ms;
  double pacer_p50_us = 0, pacer_p99_us = 0, pacer_max_us = 0;  // worst episode's
};

void add_episode(DemoReport* report, const EpisodeResult& episode, const std::string& log_path);
// The class of an episode's outcome: the world's failure by its kind's name,
// a rejected chunk by the first word group of its verdict, the rest as is.
std::string outcome_class(const std::string& outcome, world::FailureKind world_failure);
// Lines for the screen; the last is "success: K/N".
std::string summary_text(const DemoReport& report);
Status write_report_json(const std::string& path, const DemoReport& report);
// tick_latency.png, stage_latency.png in dir.
Status write_summary_plots(const std::string& dir, const DemoReport& report);
// DIR/episodes/NNNNNN_{initial,goal,final}.png and NNNNNN_joints.png.
Status write_episode_images(const std::string& dir, const std::string& stem, const EpisodeResult& episode);

}  // namespace i2a::demo
