// The flight recorder's log of one episode: everything needed to re-run it
// (i2a replay) and check it bit for bit. Written by the non-real-time side
// after the episode; the 1 kHz side only fills preallocated buffers
// (demo/tick_capture.h).
//
// Format (little-endian, version 2; version 1 logs are still read; docs/demo.md):
//   file    = magic "I2AFLOG\0" (8 bytes) | u32 version | u32 byte-order mark 0x01020304 | record*
//   record  = u32 type | u32 zero | u64 payload size | payload | u64 XXH64(type, zero, size, payload)
//   types   = 1 episode (first, once) | 2 inference | 3 check | 4 chunk | 5 ticks | 6 end (last, once)
// Payload fields are fixed-width scalars and length-prefixed (u64 count)
// arrays and strings, in the order of the structs below. The parser rejects,
// with a message naming the record and the field: bad magic, another
// version, a wrong byte-order mark, a truncated header or payload, a
// checksum mismatch, an unknown type, a payload that does not match its
// declared contents (short, long, an array count past the payload, a
// shape that does not match the data), records out of order, and a missing
// end record (a truncated log).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "common/status.h"
#include "robot/joint_types.h"

namespace i2a::demo {

inline constexpr uint32_t kFlightLogVersion = 2;  // written; 1 and 2 are read
inline constexpr uint32_t kOldestFlightLogVersion = 1;

enum class RecordType : uint32_t { kEpisode = 1, kInference = 2, kCheck = 3, kChunk = 4, kTicks = 5, kEnd = 6 };
const char* record_type_name(uint32_t type);

struct EpisodeRecord {
  std::string scene_source;        // "generated"
  uint64_t scene_seed = 0, scene_index = 0;
  std::string policy_kind;         // "engine" or "oracle"
  std::string policy_path;         // engine: the policy file
  uint64_t policy_checksum = 0;    // engine: XXH64 of the file
  uint64_t noise_seed = 0;         // inference k uses inference_seed(noise_seed, k)
  int32_t threads = 1;
  int32_t robot_model = 0;         // robot::RobotModel
  int64_t lead_ticks = 0, heartbeat_timeout_ticks = 0, rejoin_ticks = 0;
  double margin = 0.0;             // collision check margin
  robot::JointVector initial_q{};
  double initial_opening = 0.0;
  int64_t period_ns = 1000000;     // the pacer's period (1 kHz, or faster in simulated-time tests)
  int32_t goal_view_size = 256;    // the goal stage's initial view (the oracle's plan is rebuilt from it)
  // Version 2: the build that recorded it (common/build_id.h); "" in a
  // version 1 log. Another build may compute other bits (new kernels, a
  // changed contract): replay says so when the bits differ.
  std::string recorded_by;
};

// One inference: its inputs exactly as the engine read them, its seed, its
// output, and the observation's robot state.
struct InferenceRecord {
  int32_t k = 0;                    // keypose index in the episode
  uint64_t seed = 0;
  int64_t observation_tick = 0;
  robot::JointVector observed_q{};
  double opening = 0.0;             // measured gripper opening (the collision check's start)
  int64_t ncam = 0, height = 0, width = 0, nhist = 0, gripper_dim = 0, tokens = 0, dim = 0, traj_len = 1;
  std::vector<float> rgb, pcd, instruction, curr_gripper, gt_matrix;  // shapes from the counts above, B = 1
  std::vector<uint32_t> held_pixels;  // front-camera pixels of the object in the hand (the collision check's held object)
  std::vector<float> output;        // (traj_len, 8)
  bool ok = true;
  std::string error;
  double encoder_ms = 0, denoise_ms = 0, total_ms = 0;
};

// The collision check of the predicted chunk.
struct CheckRecord {
  int32_t k = 0;
  bool accepted = false;
  std::string verdict;               // safety::verdict_summary
  std::vector<robot::JointVector> waypoints;  // IK solutions (the path's knots)
  int64_t states_checked = 0;
};

struct GripperActionRecord {
  int32_t waypoint = 0;
  uint8_t kind = 0;                  // targets::GripperCommand::Kind
  double width = 0.0;
};

// One submission to the planner and what it made.
struct ChunkRecord {
  int32_t k = 0;
  int64_t status_tick = 0;           // the loop tick the planner read (timing is a recorded decision)
  int64_t observation_tick = 0;
  robot::JointVector observed_q{};
  std::vector<robot::JointVector> waypoints;
  std::vector<GripperActionRecord> gripper;
  bool ok = true;
  std::string error;
  uint64_t id = 0;
  int64_t switch_tick = 0;
  bool blended = false, stop_first = false, stale = false;
  int32_t dropped = 0;
  std::vector<double> path;          // the checked path: length, then q at each knot and at 32 even s
};

// One tick as the loop ran it: timing, what the inference side asked (the
// flags), what the loop commanded, what the robot measured, the world.
struct TickSample {
  static constexpr uint8_t kHeartbeat = 1, kBrakeRequest = 2, kFinishRequest = 4;
  int64_t tick = 0;
  int32_t elapsed = 0;
  uint64_t chunk_id = 0;
  uint8_t mode = 0, limited = 0, flags = 0, grasp_event = 0;
  int8_t held = -1;
  float gripper_target = 0, opening = 0;
  robot::JointVector q{}, q_c{};
};

struct EndRecord {
  bool completed = false, success = false;
  std::string outcome;               // why the episode ended
  double position_error = 0, angle_error = 0;
  std::string failure;               // the world's first failure, "" if none
  int64_t ticks = 0, dropped_ticks = 0;
  int64_t records = 0;               // records before this one
};

struct FlightLog {
  uint32_t version = kFlightLogVersion;  // of the file read; encode writes kFlightLogVersion
  EpisodeRecord episode;
  std::vector<InferenceRecord> inferences;
  std::vector<CheckRecord> checks;
  std::vector<ChunkRecord> chunks;
  std::vector<TickSample> ticks;
  EndRecord end;
};

// Serialise; ticks go out in records of at most `ticks_per_record`.
std::vector<uint8_t> encode_flight_log(const FlightLog& log, size_t ticks_per_record = 4096);
Status write_flight_log(const std::string& path, const FlightLog& log);  // atomic: temp name, fsync, rename
Result<FlightLog> parse_flight_log(std::span<const uint8_t> bytes);
Result<FlightLog> read_flight_log(const std::string& path);

}  // namespace i2a::demo
