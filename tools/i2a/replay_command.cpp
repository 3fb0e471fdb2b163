// i2a replay LOG [--policy P]
//
// Re-runs an episode from its flight-recorder log (demo/replay.h): every
// inference from its recorded inputs and seed, the planner and the 1 kHz
// loop in simulated time with the recorded timing, and checks bit for bit
// that the chunks and the commands are the same. Exit 0 when every record
// matches; 1 naming the first record that differs, or on a log the parser
// rejects (the message names the record and field); 2 on bad usage. A
// mismatch of a log that another build recorded says so: new kernels or a
// changed numerics contract compute other bits, which is not a fault of the
// log or of the robot side.
#include <cstdio>
#include <string>

#include "common/build_id.h"
#include "demo/flight_log.h"
#include "demo/replay.h"
#include "tools/i2a/commands.h"

namespace i2a::cli {

int replay_main(int argc, char** argv) {
  std::string log_path, policy;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--policy" && i + 1 < argc) {
      policy = argv[++i];
    } else if (!a.empty() && a[0] != '-' && log_path.empty()) {
      log_path = a;
    } else {
      std::fprintf(stderr, "i2a replay: unexpected argument '%s'\nusage: i2a replay LOG [--policy P]\n", a.c_str());
      return 2;
    }
  }
  if (log_path.empty()) {
    std::fprintf(stderr, "usage: i2a replay LOG [--policy P]\n");
    return 2;
  }
  Result<demo::FlightLog> log = demo::read_flight_log(log_path);
  if (!log.is_ok()) {
    std::fprintf(stderr, "i2a replay: %s\n", log.status().message().c_str());
    return 1;
  }
  Result<demo::ReplayReport> r = demo::replay_flight_log(log.value(), policy);
  if (!r.is_ok()) {
    std::fprintf(stderr, "i2a replay: %s\n", r.status().message().c_str());
    return 1;
  }
  const demo::ReplayReport& rep = r.value();
  if (!rep.match) {
    std::printf("i2a replay: %s: MISMATCH: %s\n", log_path.c_str(), rep.first_mismatch.c_str());
    const std::string& by = log.value().episode.recorded_by;
    if (by != build_id()) {
      std::printf("i2a replay: note: the log was recorded by %s, this is i2a %s: another build may compute other bits\n",
                  by.empty() ? "an i2a build older than flight log version 2 (no build id)" : ("i2a " + by).c_str(),
                  build_id());
    }
    return 1;
  }
  std::printf("i2a replay: %s: every record matches (%d inferences, %d checks, %d chunks, %lld ticks)\n", log_path.c_str(), rep.inferences,
              rep.checks, rep.chunks, static_cast<long long>(rep.ticks));
  return 0;
}

}  // namespace i2a::cli
