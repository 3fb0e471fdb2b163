// Fuzz target: the flight recorder's log parser (demo/flight_log.h) must
// reject or accept any byte string cleanly. Each input is parsed as it is,
// and again with every record's checksum recomputed (walking the declared
// sizes), so that mutations reach the field decoding behind the checksums.
// An accepted log must survive a round trip: encode(parse(x)) parses to
// the same bytes.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

#include <xxhash.h>

#include "demo/flight_log.h"

namespace {

void check(const std::vector<uint8_t>& bytes) {
  auto r = i2a::demo::parse_flight_log(bytes);
  if (!r.is_ok()) return;
  const std::vector<uint8_t> again = i2a::demo::encode_flight_log(r.value());
  auto r2 = i2a::demo::parse_flight_log(again);
  if (!r2.is_ok()) __builtin_trap();
  if (i2a::demo::encode_flight_log(r2.value()) != again) __builtin_trap();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::vector<uint8_t> bytes(data, data + size);
  check(bytes);
  size_t pos = 16;
  while (pos + 16 <= bytes.size()) {
    uint64_t n = 0;
    std::memcpy(&n, bytes.data() + pos + 8, 8);
    if (n > bytes.size() - pos - 16 || bytes.size() - pos - 16 - n < 8) break;
    const uint64_t sum = XXH64(bytes.data() + pos, 16 + static_cast<size_t>(n), 0);
    std::memcpy(bytes.data() + pos + 16 + n, &sum, 8);
    pos += 16 + static_cast<size_t>(n) + 8;
  }
  check(bytes);
  return 0;
}
