#include "demo/flight_log.h"

#include <fcntl.h>
#include <unistd.h>

#include <cstring>
#include <fstream>
#include <iterator>
#include <type_traits>

#include <xxhash.h>

namespace i2a::demo {
namespace {

constexpr char kMagic[8] = {'I', '2', 'A', 'F', 'L', 'O', 'G', '\0'};
constexpr uint32_t kByteOrderMark = 0x01020304u;
constexpr size_t kFileHeader = 16, kRecordHeader = 16, kRecordTrailer = 8;

// ---- writing ----
class Out {
 public:
  template <typename T>
  void put(T v) {
    static_assert(std::is_trivially_copyable_v<T>);
    const auto* p = reinterpret_cast<const uint8_t*>(&v);
    bytes.insert(bytes.end(), p, p + sizeof(T));
  }
  void str(const std::string& s) {
    put<uint64_t>(s.size());
    bytes.insert(bytes.end(), s.begin(), s.end());
  }
  template <typename T>
  void array(const std::vector<T>& v) {
    put<uint64_t>(v.size());
    for (const T& x : v) put(x);
  }
  void joints(const robot::JointVector& q) {
    for (double x : q) put(x);
  }
  std::vector<uint8_t> bytes;
};

void begin_record(std::vector<uint8_t>* file, RecordType type, const std::vector<uint8_t>& payload) {
  Out h;
  h.put(static_cast<uint32_t>(type));
  h.put<uint32_t>(0);
  h.put<uint64_t>(payload.size());
  XXH64_state_t* state = XXH64_createState();
  XXH64_reset(state, 0);
  XXH64_update(state, h.bytes.data(), h.bytes.size());
  XXH64_update(state, payload.data(), payload.size());
  const uint64_t sum = XXH64_digest(state);
  XXH64_freeState(state);
  file->insert(file->end(), h.bytes.begin(), h.bytes.end());
  file->insert(file->end(), payload.begin(), payload.end());
  const auto* p = reinterpret_cast<const uint8_t*>(&sum);
  file->insert(file->end(), p, p + 8);
}

void encode(Out& o, const EpisodeRecord& e) {
  o.str(e.scene_source);
  o.put(e.scene_seed);
  o.put(e.scene_index);
  o.str(e.policy_kind);
  o.str(e.policy_path);
  o.put(e.policy_checksum);
  o.put(e.noise_seed);
  o.put(e.threads);
  o.put(e.robot_model);
  o.put(e.lead_ticks);
  o.put(e.heartbeat_timeout_ticks);
  o.put(e.rejoin_ticks);
  o.put(e.margin);
  o.joints(e.initial_q);
  o.put(e.initial_opening);
  o.put(e.period_ns);
  o.put(e.goal_view_size);
  o.str(e.recorded_by);
}

void encode(Out& o, const InferenceRecord& r) {
  o.put(r.k);
  o.put(r.seed);
  o.put(r.observation_tick);
  o.joints(r.observed_q);
  o.put(r.opening);
  for (int64_t v : {r.ncam, r.height, r.width, r.nhist, r.gripper_dim, r.tokens, r.dim, r.traj_len}) o.put(v);
  o.array(r.rgb);
  o.array(r.pcd);
  o.array(r.instruction);
  o.array(r.curr_gripper);
  o.array(r.gt_matrix);
  o.array(r.held_pixels);
  o.array(r.output);
  o.put<uint8_t>(r.ok ? 1 : 0);
  o.str(r.error);
  o.put(r.encoder_ms);
  o.put(r.denoise_ms);
  o.put(r.total_ms);
}

void encode(Out& o, const CheckRecord& r) {
  o.put(r.k);
  o.put<uint8_t>(r.accepted ? 1 : 0);
  o.str(r.verdict);
  o.put<uint64_t>(r.waypoints.size());
  for (const auto& q : r.waypoints) o.joints(q);
  o.put(r.states_checked);
}

void encode(Out& o, const ChunkRecord& r) {
  o.put(r.k);
  o.put(r.status_tick);
  o.put(r.observation_tick);
  o.joints(r.observed_q);
  o.put<uint64_t>(r.waypoints.size());
  for (const auto& q : r.waypoints) o.joints(q);
  o.put<uint64_t>(r.gripper.size());
  for (const auto& g : r.gripper) {
    o.put(g.waypoint);
    o.put(g.kind);
    o.put(g.width);
  }
  o.put<uint8_t>(r.ok ? 1 : 0);
  o.str(r.error);
  o.put(r.id);
  o.put(r.switch_tick);
  o.put<uint8_t>(r.blended ? 1 : 0);
  o.put<uint8_t>(r.stop_first ? 1 : 0);
  o.put<uint8_t>(r.stale ? 1 : 0);
  o.put(r.dropped);
  o.array(r.path);
}

void encode(Out& o, const TickSample& t) {
  o.put(t.tick);
  o.put(t.elapsed);
  o.put(t.chunk_id);
  o.put(t.mode);
  o.put(t.limited);
  o.put(t.flags);
  o.put(t.grasp_event);
  o.put(t.held);
  o.put(t.gripper_target);
  o.put(t.opening);
  o.joints(t.q);
  o.joints(t.q_c);
}

void encode(Out& o, const EndRecord& e) {
  o.put<uint8_t>(e.completed ? 1 : 0);
  o.put<uint8_t>(e.success ? 1 : 0);
  o.str(e.outcome);
  o.put(e.position_error);
  o.put(e.angle_error);
  o.str(e.failure);
  o.put(e.ticks);
  o.put(e.dropped_ticks);
  o.put(e.records);
}

// ---- reading ----
class In {
 public:
  In(std::span<const uint8_t> b, std::string where) : bytes_(b), where_(std::move(where)) {}

  template <typename T>
  bool get(T* v, const char* field) {
    if (!ok_) return false;
    if (bytes_.size() - pos_ < sizeof(T)) return fail(field, "runs past the end of the payload");
    std::memcpy(v, bytes_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return true;
  }
  bool flag(bool* v, const char* field) {
    uint8_t b = 0;
    if (!get(&b, field)) return false;
    if (b > 1) return fail(field, "is " + std::to_string(b) + ", expected 0 or 1");
    *v = b == 1;
    return true;
  }
  bool count(uint64_t* n, size_t element, const char* field) {
    if (!get(n, field)) return false;
    if (element > 0 && *n > (bytes_.size() - pos_) / element) {
      return fail(field, "count " + std::to_string(*n) + " runs past the end of the payload");
    }
    return true;
  }
  bool str(std::string* s, const char* field) {
    uint64_t n = 0;
    if (!count(&n, 1, field)) return false;
    s->assign(reinterpret_cast<const char*>(bytes_.data() + pos_), static_cast<size_t>(n));
    pos_ += static_cast<size_t>(n);
    return true;
  }
  template <typename T>
  bool array(std::vector<T>* v, const char* field) {
    uint64_t n = 0;
    if (!count(&n, sizeof(T), field)) return false;
    v->resize(static_cast<size_t>(n));
    if (n > 0) std::memcpy(v->data(), bytes_.data() + pos_, static_cast<size_t>(n) * sizeof(T));
    pos_ += static_cast<size_t>(n) * sizeof(T);
    return true;
  }
  bool joints(robot::JointVector* q, const char* field) {
    for (double& x : *q) {
      if (!get(&x, field)) return false;
    }
    return true;
  }
  bool joint_list(std::vector<robot::JointVector>* v, const char* field) {
    uint64_t n = 0;
    if (!count(&n, sizeof(double) * robot::kArmDof, field)) return false;
    v->resize(static_cast<size_t>(n));
    for (auto& q : *v) {
      if (!joints(&q, field)) return false;
    }
    return true;
  }
  bool fail(const char* field, const std::string& what) {
    if (ok_) status_ = Status::error(where_ + ": field '" + field + "' " + what);
    ok_ = false;
    return false;
  }
  Status finish() {
    if (ok_ && pos_ != bytes_.size()) {
      status_ = Status::error(where_ + ": " + std::to_string(bytes_.size() - pos_) + " bytes after the last field");
      ok_ = false;
    }
    return ok_ ? Status::ok() : status_;
  }
  bool ok() const { return ok_; }

 private:
  std::span<const uint8_t> bytes_;
  size_t pos_ = 0;
  std::string where_;
  bool ok_ = true;
  Status status_;
};

void decode(In& in, EpisodeRecord* e, uint32_t version) {
  in.str(&e->scene_source, "scene_source");
  in.get(&e->scene_seed, "scene_seed");
  in.get(&e->scene_index, "scene_index");
  in.str(&e->policy_kind, "policy_kind");
  in.str(&e->policy_path, "policy_path");
  in.get(&e->policy_checksum, "policy_checksum");
  in.get(&e->noise_seed, "noise_seed");
  in.get(&e->threads, "threads");
  in.get(&e->robot_model, "robot_model");
  in.get(&e->lead_ticks, "lead_ticks");
  in.get(&e->heartbeat_timeout_ticks, "heartbeat_timeout_ticks");
  in.get(&e->rejoin_ticks, "rejoin_ticks");
  in.get(&e->margin, "margin");
  in.joints(&e->initial_q, "initial_q");
  in.get(&e->initial_opening, "initial_opening");
  in.get(&e->period_ns, "period_ns");
  if (in.get(&e->goal_view_size, "goal_view_size") && (e->goal_view_size < 8 || e->goal_view_size > 2048)) {
    in.fail("goal_view_size", "is " + std::to_string(e->goal_view_size) + ", expected 8..2048");
  }
  if (version >= 2) in.str(&e->recorded_by, "recorded_by");
  if (in.ok() && (e->threads < 1 || e->threads > 2)) in.fail("threads", "is " + std::to_string(e->threads) + ", expected 1 or 2");
  if (in.ok() && (e->robot_model < 0 || e->robot_model > 1)) in.fail("robot_model", "is " + std::to_string(e->robot_model) + ", expected 0 (panda) or 1 (fr3)");
  if (in.ok() && (e->lead_ticks < 1 || e->lead_ticks > 100000)) in.fail("lead_ticks", "is " + std::to_string(e->lead_ticks) + ", expected 1..100000");
  if (in.ok() && !(e->margin >= 0.001 && e->margin <= 0.2)) in.fail("margin", "is " + std::to_string(e->margin) + ", expected 0.001..0.2 m");
}

void decode(In& in, InferenceRecord* r) {
  in.get(&r->k, "k");
  in.get(&r->seed, "seed");
  in.get(&r->observation_tick, "observation_tick");
  in.joints(&r->observed_q, "observed_q");
  in.get(&r->opening, "opening");
  static constexpr const char* kDims[] = {"ncam", "height", "width", "nhist", "gripper_dim", "tokens", "dim", "traj_len"};
  int64_t* dims[] = {&r->ncam, &r->height, &r->width, &r->nhist, &r->gripper_dim, &r->tokens, &r->dim, &r->traj_len};
  for (size_t i = 0; i < 8; ++i) {
    if (in.get(dims[i], kDims[i]) && (*dims[i] < 0 || *dims[i] > 4096)) in.fail(kDims[i], "is " + std::to_string(*dims[i]) + ", expected 0..4096");
  }
  in.array(&r->rgb, "rgb");
  in.array(&r->pcd, "pcd");
  in.array(&r->instruction, "instruction");
  in.array(&r->curr_gripper, "curr_gripper");
  in.array(&r->gt_matrix, "gt_matrix");
  in.array(&r->held_pixels, "held_pixels");
  in.array(&r->output, "output");
  in.flag(&r->ok, "ok");
  in.str(&r->error, "error");
  in.get(&r->encoder_ms, "encoder_ms");
  in.get(&r->denoise_ms, "denoise_ms");
  in.get(&r->total_ms, "total_ms");
  if (!in.ok()) return;
  const auto expect = [&](const char* field, size_t have, int64_t want) {
    if (static_cast<int64_t>(have) != want) {
      in.fail(field, "holds " + std::to_string(have) + " values, its shape says " + std::to_string(want));
    }
  };
  const int64_t image = r->ncam * 3 * r->height * r->width;
  expect("rgb", r->rgb.size(), image);
  expect("pcd", r->pcd.size(), image);
  expect("instruction", r->instruction.size(), r->tokens * r->dim);
  expect("curr_gripper", r->curr_gripper.size(), r->nhist * r->gripper_dim);
  if (!r->gt_matrix.empty()) expect("gt_matrix", r->gt_matrix.size(), 16);
  if (r->ok) expect("output", r->output.size(), r->traj_len * 8);
  for (uint32_t px : r->held_pixels) {
    if (in.ok() && static_cast<int64_t>(px) >= r->height * r->width) {
      in.fail("held_pixels", "pixel " + std::to_string(px) + " outside the " + std::to_string(r->height) + "x" + std::to_string(r->width) + " image");
    }
  }
}

void decode(In& in, CheckRecord* r) {
  in.get(&r->k, "k");
  in.flag(&r->accepted, "accepted");
  in.str(&r->verdict, "verdict");
  in.joint_list(&r->waypoints, "waypoints");
  in.get(&r->states_checked, "states_checked");
}

void decode(In& in, ChunkRecord* r) {
  in.get(&r->k, "k");
  in.get(&r->status_tick, "status_tick");
  in.get(&r->observation_tick, "observation_tick");
  in.joints(&r->observed_q, "observed_q");
  in.joint_list(&r->waypoints, "waypoints");
  uint64_t n = 0;
  if (in.count(&n, sizeof(int32_t) + 1 + sizeof(double), "gripper")) {
    r->gripper.resize(static_cast<size_t>(n));
    for (auto& g : r->gripper) {
      in.get(&g.waypoint, "gripper.waypoint");
      in.get(&g.kind, "gripper.kind");
      in.get(&g.width, "gripper.width");
      if (in.ok() && (g.waypoint < 0 || static_cast<size_t>(g.waypoint) >= r->waypoints.size())) {
        in.fail("gripper.waypoint", std::to_string(g.waypoint) + " is not one of the " + std::to_string(r->waypoints.size()) + " waypoints");
      }
    }
  }
  in.flag(&r->ok, "ok");
  in.str(&r->error, "error");
  in.get(&r->id, "id");
  in.get(&r->switch_tick, "switch_tick");
  in.flag(&r->blended, "blended");
  in.flag(&r->stop_first, "stop_first");
  in.flag(&r->stale, "stale");
  in.get(&r->dropped, "dropped");
  in.array(&r->path, "path");
}

void decode(In& in, TickSample* t) {
  in.get(&t->tick, "tick");
  in.get(&t->elapsed, "elapsed");
  in.get(&t->chunk_id, "chunk_id");
  in.get(&t->mode, "mode");
  in.get(&t->limited, "limited");
  in.get(&t->flags, "flags");
  in.get(&t->grasp_event, "grasp_event");
  in.get(&t->held, "held");
  in.get(&t->gripper_target, "gripper_target");
  in.get(&t->opening, "opening");
  in.joints(&t->q, "q");
  in.joints(&t->q_c, "q_c");
}

constexpr size_t kTickBytes = 8 + 4 + 8 + 4 + 1 + 4 + 4 + 2 * 8 * robot::kArmDof;

void decode(In& in, EndRecord* e) {
  in.flag(&e->completed, "completed");
  in.flag(&e->success, "success");
  in.str(&e->outcome, "outcome");
  in.get(&e->position_error, "position_error");
  in.get(&e->angle_error, "angle_error");
  in.str(&e->failure, "failure");
  in.get(&e->ticks, "ticks");
  in.get(&e->dropped_ticks, "dropped_ticks");
  in.get(&e->records, "records");
}

template <typename T>
std::vector<uint8_t> payload_of(const T& v) {
  Out o;
  encode(o, v);
  return std::move(o.bytes);
}

}  // namespace

const char* record_type_name(uint32_t type) {
  switch (type) {
    case 1: return "episode";
    case 2: return "inference";
    case 3: return "check";
    case 4: return "chunk";
    case 5: return "ticks";
    case 6: return "end";
    default: return "unknown";
  }
}

std::vector<uint8_t> encode_flight_log(const FlightLog& log, size_t ticks_per_record) {
  if (ticks_per_record == 0) ticks_per_record = 4096;
  std::vector<uint8_t> file(kMagic, kMagic + 8);
  Out h;
  h.put(kFlightLogVersion);
  h.put(kByteOrderMark);
  file.insert(file.end(), h.bytes.begin(), h.bytes.end());
  int64_t records = 0;
  begin_record(&file, RecordType::kEpisode, payload_of(log.episode));
  ++records;
  for (const auto& r : log.inferences) begin_record(&file, RecordType::kInference, payload_of(r)), ++records;
  for (const auto& r : log.checks) begin_record(&file, RecordType::kCheck, payload_of(r)), ++records;
  for (const auto& r : log.chunks) begin_record(&file, RecordType::kChunk, payload_of(r)), ++records;
  for (size_t first = 0; first < log.ticks.size(); first += ticks_per_record) {
    Out o;
    const size_t n = std::min(ticks_per_record, log.ticks.size() - first);
    o.put<uint64_t>(n);
    for (size_t i = 0; i < n; ++i) encode(o, log.ticks[first + i]);
    begin_record(&file, RecordType::kTicks, o.bytes);
    ++records;
  }
  EndRecord end = log.end;
  end.records = records;
  begin_record(&file, RecordType::kEnd, payload_of(end));
  return file;
}

Status write_flight_log(const std::string& path, const FlightLog& log) {
  const std::vector<uint8_t> bytes = encode_flight_log(log);
  const std::string tmp = path + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) return Status::error("flight log: cannot create '" + tmp + "'");
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t w = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (w <= 0) {
      ::close(fd);
      return Status::error("flight log: cannot write '" + tmp + "'");
    }
    done += static_cast<size_t>(w);
  }
  const bool synced = ::fsync(fd) == 0;
  ::close(fd);
  if (!synced || std::rename(tmp.c_str(), path.c_str()) != 0) return Status::error("flight log: cannot finish '" + path + "'");
  return Status::ok();
}

Result<FlightLog> parse_flight_log(std::span<const uint8_t> b) {
  if (b.size() < kFileHeader) return Status::error("flight log: truncated file header (" + std::to_string(b.size()) + " of 16 bytes)");
  if (std::memcmp(b.data(), kMagic, 8) != 0) return Status::error("flight log: bad magic (not an i2a flight log)");
  uint32_t version = 0, bom = 0;
  std::memcpy(&version, b.data() + 8, 4);
  std::memcpy(&bom, b.data() + 12, 4);
  if (bom != kByteOrderMark) return Status::error("flight log: byte-order mark is not 0x01020304 (written on another byte order, or corrupt)");
  if (version < kOldestFlightLogVersion || version > kFlightLogVersion) {
    return Status::error("flight log: version " + std::to_string(version) + " not supported (this build reads " +
                         std::to_string(kOldestFlightLogVersion) + " to " + std::to_string(kFlightLogVersion) + ")");
  }
  FlightLog log;
  log.version = version;
  size_t pos = kFileHeader;
  int64_t index = 0;
  bool have_episode = false, have_end = false;
  uint32_t last_type = 0;
  while (pos < b.size()) {
    const std::string where = "flight log: record " + std::to_string(index) + " at byte " + std::to_string(pos);
    if (have_end) return Status::error(where + ": data after the end record");
    if (b.size() - pos < kRecordHeader) return Status::error(where + ": truncated record header");
    uint32_t type = 0, zero = 0;
    uint64_t size = 0;
    std::memcpy(&type, b.data() + pos, 4);
    std::memcpy(&zero, b.data() + pos + 4, 4);
    std::memcpy(&size, b.data() + pos + 8, 8);
    const std::string named = where + " (" + record_type_name(type) + ")";
    if (type < 1 || type > 6) return Status::error(where + ": unknown record type " + std::to_string(type));
    if (zero != 0) return Status::error(named + ": reserved word is " + std::to_string(zero) + ", expected 0");
    if (size > b.size() - pos - kRecordHeader || b.size() - pos - kRecordHeader - size < kRecordTrailer) {
      return Status::error(named + ": payload of " + std::to_string(size) + " bytes and its checksum run past the end of the file (truncated)");
    }
    const auto payload = b.subspan(pos + kRecordHeader, static_cast<size_t>(size));
    uint64_t stored = 0;
    std::memcpy(&stored, b.data() + pos + kRecordHeader + size, 8);
    if (XXH64(b.data() + pos, kRecordHeader + static_cast<size_t>(size), 0) != stored) return Status::error(named + ": checksum mismatch (corrupt)");
    // Order: episode first, then inference/check/chunk in any order, ticks, end.
    if (!have_episode && type != 1) return Status::error(named + ": the first record must be the episode record");
    if (have_episode && type == 1) return Status::error(named + ": a second episode record");
    if (last_type == 5 && type >= 2 && type <= 4) return Status::error(named + ": after the tick records");
    In in(payload, named);
    switch (static_cast<RecordType>(type)) {
      case RecordType::kEpisode: decode(in, &log.episode, version); have_episode = true; break;
      case RecordType::kInference: decode(in, &log.inferences.emplace_back()); break;
      case RecordType::kCheck: decode(in, &log.checks.emplace_back()); break;
      case RecordType::kChunk: decode(in, &log.chunks.emplace_back()); break;
      case RecordType::kTicks: {
        uint64_t n = 0;
        if (in.count(&n, kTickBytes, "count")) {
          for (uint64_t i = 0; i < n && in.ok(); ++i) decode(in, &log.ticks.emplace_back());
        }
        break;
      }
      case RecordType::kEnd:
        decode(in, &log.end);
        have_end = true;
        if (in.ok() && log.end.records != index) {
          return Status::error(named + ": says " + std::to_string(log.end.records) + " records came before it, the file has " + std::to_string(index));
        }
        break;
    }
    I2A_RETURN_IF_ERROR(in.finish());
    last_type = type;
    pos += kRecordHeader + static_cast<size_t>(size) + kRecordTrailer;
    ++index;
  }
  if (!have_end) return Status::error("flight log: no end record after " + std::to_string(index) + " records (truncated log)");
  for (size_t i = 1; i < log.ticks.size(); ++i) {
    if (log.ticks[i].tick <= log.ticks[i - 1].tick) {
      return Status::error("flight log: tick sample " + std::to_string(i) + " has tick " + std::to_string(log.ticks[i].tick) +
                           ", not after the previous " + std::to_string(log.ticks[i - 1].tick));
    }
  }
  return log;
}

Result<FlightLog> read_flight_log(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return Status::error("flight log: cannot open '" + path + "'");
  std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  Result<FlightLog> log = parse_flight_log(bytes);
  if (!log.is_ok()) return log.status().with_context("'" + path + "': ");
  return log;
}

}  // namespace i2a::demo
