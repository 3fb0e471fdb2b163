// i2a replay: re-runs an episode from its flight log and checks it bit for
// bit. Each recorded inference is run again from its recorded inputs and
// seed (the engine on the recorded policy file, checked by its XXH64; the
// oracle by rebuilding the expert's plan from the scene and the goal stage);
// the IK of each prediction and the collision scene of each observation are
// rebuilt; the planner and the 1 kHz loop run in simulated time on the
// simulator, with the recorded timing (elapsed periods per tick, the tick at
// which each chunk was planned, the ticks at which the inference side beat
// the heartbeat, asked to brake or to finish: timing is a recorded decision,
// like the noise). Then the chunks (ids, switch ticks, the checked path's
// samples, verdicts) and every tick's command and state are compared with
// the log, exactly. The first record that differs is named.
#pragma once

#include <string>

#include "common/status.h"
#include "demo/flight_log.h"

namespace i2a::demo {

struct ReplayReport {
  bool match = true;
  std::string first_mismatch;        // "" when everything matches
  int inferences = 0, checks = 0, chunks = 0;
  int64_t ticks = 0;
};

// policy_path: "" = the path recorded in the log. Errors: a policy that
// cannot be loaded or is not the recorded one, an oracle scene that cannot
// be rebuilt.
Result<ReplayReport> replay_flight_log(const FlightLog& log, const std::string& policy_path);

}  // namespace i2a::demo
