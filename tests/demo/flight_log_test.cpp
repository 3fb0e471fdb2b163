// The flight log's format: a round trip, and one corrupt or truncated file
// per named error.
#include <gtest/gtest.h>

#include <cstring>

#include <xxhash.h>

#include "demo/flight_log.h"

namespace i2a::demo {
namespace {

FlightLog small_log() {
  FlightLog log;
  log.episode.scene_source = "generated";
  log.episode.scene_seed = 1000;
  log.episode.policy_kind = "oracle";
  log.episode.lead_ticks = 200;
  log.episode.margin = 0.005;
  InferenceRecord& r = log.inferences.emplace_back();
  r.k = 0;
  r.ncam = 1;
  r.height = r.width = 2;
  r.nhist = 1;
  r.gripper_dim = 8;
  r.rgb.assign(12, 0.5f);
  r.pcd.assign(12, 1.0f);
  r.curr_gripper.assign(8, 0.25f);
  r.output.assign(8, 0.125f);
  CheckRecord& c = log.checks.emplace_back();
  c.accepted = true;
  c.waypoints.push_back({0.1, 0.2, 0.3, -1.0, 0.0, 1.5, 0.7});
  ChunkRecord& ch = log.chunks.emplace_back();
  ch.waypoints = c.waypoints;
  ch.gripper.push_back({0, 1, 0.08});
  ch.id = 1;
  ch.path = {1.0, 2.0};
  for (int i = 0; i < 10; ++i) {
    TickSample t;
    t.tick = i;
    t.elapsed = i == 0 ? 0 : 1;
    t.q_c[0] = 0.001 * i;
    log.ticks.push_back(t);
  }
  log.end.outcome = "success";
  log.end.success = log.end.completed = true;
  return log;
}

std::string error_of(const std::vector<uint8_t>& bytes) {
  Result<FlightLog> r = parse_flight_log(bytes);
  return r.is_ok() ? std::string("(parsed)") : r.status().message();
}

// Rewrites the checksum of the record at `offset` (after editing its payload).
void reseal(std::vector<uint8_t>* b, size_t offset) {
  uint64_t size = 0;
  std::memcpy(&size, b->data() + offset + 8, 8);
  const uint64_t sum = XXH64(b->data() + offset, 16 + static_cast<size_t>(size), 0);
  std::memcpy(b->data() + offset + 16 + size, &sum, 8);
}

TEST(FlightLog, RoundTripKeepsEveryField) {
  const FlightLog log = small_log();
  const std::vector<uint8_t> bytes = encode_flight_log(log, 3);  // ticks over 4 records
  Result<FlightLog> r = parse_flight_log(bytes);
  ASSERT_TRUE(r.is_ok()) << r.status().message();
  EXPECT_EQ(r.value().ticks.size(), 10u);
  EXPECT_EQ(r.value().ticks[9].q_c[0], 0.001 * 9);
  EXPECT_EQ(r.value().chunks[0].gripper[0].width, 0.08);
  EXPECT_EQ(r.value().inferences[0].output, log.inferences[0].output);
  EXPECT_EQ(r.value().end.records, 1 + 1 + 1 + 1 + 4);
  EXPECT_EQ(encode_flight_log(r.value(), 3), bytes);
}

TEST(FlightLog, RecordsTheBuildThatWroteIt) {
  FlightLog log = small_log();
  log.episode.recorded_by = "0.1.0+1a2b3c4d5e6f";
  const std::vector<uint8_t> bytes = encode_flight_log(log);
  uint32_t version = 0;
  std::memcpy(&version, bytes.data() + 8, 4);
  EXPECT_EQ(version, 2u);
  Result<FlightLog> r = parse_flight_log(bytes);
  ASSERT_TRUE(r.is_ok()) << r.status().message();
  EXPECT_EQ(r.value().version, 2u);
  EXPECT_EQ(r.value().episode.recorded_by, "0.1.0+1a2b3c4d5e6f");
}

// A version 1 log (no recorded_by) is still read: the same file as version
// 2 with an empty recorded_by, less that string's 8-byte length, version 1.
TEST(FlightLog, AVersionOneLogIsStillRead) {
  const FlightLog log = small_log();  // recorded_by ""
  std::vector<uint8_t> b = encode_flight_log(log);
  uint64_t size = 0;
  std::memcpy(&size, b.data() + 16 + 8, 8);
  const size_t empty_string_at = 16 + 16 + static_cast<size_t>(size) - 8;
  uint64_t length = 1;
  std::memcpy(&length, b.data() + empty_string_at, 8);
  ASSERT_EQ(length, 0u) << "the episode payload ends with recorded_by";
  b.erase(b.begin() + static_cast<std::ptrdiff_t>(empty_string_at), b.begin() + static_cast<std::ptrdiff_t>(empty_string_at) + 8);
  size -= 8;
  std::memcpy(b.data() + 16 + 8, &size, 8);
  reseal(&b, 16);
  const uint32_t one = 1;
  std::memcpy(b.data() + 8, &one, 4);
  Result<FlightLog> r = parse_flight_log(b);
  ASSERT_TRUE(r.is_ok()) << r.status().message();
  EXPECT_EQ(r.value().version, 1u);
  EXPECT_EQ(r.value().episode.recorded_by, "");
  EXPECT_EQ(r.value().episode.scene_seed, 1000u);
  EXPECT_EQ(r.value().ticks.size(), 10u);
  // The same bytes called version 2 miss recorded_by: a named error.
  const uint32_t two = 2;
  std::memcpy(b.data() + 8, &two, 4);
  EXPECT_NE(error_of(b).find("recorded_by"), std::string::npos) << error_of(b);
}

TEST(FlightLog, EveryCorruptionHasItsNamedError) {
  const std::vector<uint8_t> good = encode_flight_log(small_log());
  {
    auto b = good;
    b[0] = 'X';
    EXPECT_NE(error_of(b).find("bad magic"), std::string::npos) << error_of(b);
  }
  {
    auto b = good;
    b[8] = 9;
    EXPECT_NE(error_of(b).find("version 9 not supported (this build reads 1 to 2)"), std::string::npos) << error_of(b);
  }
  {
    auto b = good;
    b[12] = 0x01;
    b[15] = 0x04;
    EXPECT_NE(error_of(b).find("byte-order mark"), std::string::npos) << error_of(b);
  }
  {
    auto b = std::vector<uint8_t>(good.begin(), good.begin() + 10);
    EXPECT_NE(error_of(b).find("truncated file header"), std::string::npos) << error_of(b);
  }
  {
    auto b = good;
    b[16 + 16 + 3] ^= 0x40;  // a byte of the episode payload
    EXPECT_NE(error_of(b).find("record 0 at byte 16 (episode): checksum mismatch"), std::string::npos) << error_of(b);
  }
  {
    auto b = good;
    b[16] = 42;
    EXPECT_NE(error_of(b).find("unknown record type 42"), std::string::npos) << error_of(b);
  }
  {
    // Cut inside the last record, and exactly before the end record.
    auto b = std::vector<uint8_t>(good.begin(), good.end() - 5);
    EXPECT_NE(error_of(b).find("(end): payload of"), std::string::npos) << error_of(b);
    EXPECT_NE(error_of(b).find("truncated"), std::string::npos) << error_of(b);
    FlightLog no_end = small_log();
    const std::vector<uint8_t> full = encode_flight_log(no_end);
    uint64_t end_size = 0;
    // The end record is the last one: find its start by walking the records.
    size_t pos = 16, last = 16;
    while (pos < full.size()) {
      last = pos;
      std::memcpy(&end_size, full.data() + pos + 8, 8);
      pos += 16 + static_cast<size_t>(end_size) + 8;
    }
    auto cut = std::vector<uint8_t>(full.begin(), full.begin() + static_cast<std::ptrdiff_t>(last));
    EXPECT_NE(error_of(cut).find("no end record"), std::string::npos) << error_of(cut);
  }
  {
    // A payload whose array count runs past it (checksum resealed, so the
    // parser's field checks are what catch it).
    auto b = good;
    // Episode payload starts with the scene_source string length (u64).
    const uint64_t huge = 1ull << 40;
    std::memcpy(b.data() + 32, &huge, 8);
    reseal(&b, 16);
    EXPECT_NE(error_of(b).find("field 'scene_source' count 1099511627776 runs past the end of the payload"), std::string::npos) << error_of(b);
  }
  {
    // An inference whose rgb holds fewer values than its shape says.
    FlightLog bad = small_log();
    bad.inferences[0].rgb.pop_back();
    EXPECT_NE(error_of(encode_flight_log(bad)).find("(inference): field 'rgb' holds 11 values, its shape says 12"), std::string::npos)
        << error_of(encode_flight_log(bad));
  }
  {
    // Ticks out of order.
    FlightLog bad = small_log();
    bad.ticks[5].tick = 2;
    EXPECT_NE(error_of(encode_flight_log(bad)).find("tick sample 5 has tick 2"), std::string::npos);
  }
  {
    // A gripper action on a waypoint the chunk does not have.
    FlightLog bad = small_log();
    bad.chunks[0].gripper[0].waypoint = 3;
    EXPECT_NE(error_of(encode_flight_log(bad)).find("field 'gripper.waypoint' 3 is not one of the 1 waypoints"), std::string::npos)
        << error_of(encode_flight_log(bad));
  }
}

}  // namespace
}  // namespace i2a::demo
