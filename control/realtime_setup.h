// Real-time set-up of the calling thread, as libfranka's RealtimeConfig:
// kEnforce refuses to run without it (kEnforce), kTry takes what the system
// permits and says what it did not get, kOff changes nothing.
//   - mlockall(MCL_CURRENT | MCL_FUTURE) and a pre-faulted stack: no page
//     fault in the loop;
//   - SCHED_FIFO at `priority` for this thread;
//   - affinity to `cpu` (-1: leave it).
#pragma once

#include <string>

#include "common/status.h"

namespace i2a::control {

enum class RtMode { kEnforce, kTry, kOff };

// "enforce" / "try" / "off".
Status parse_rt_mode(const std::string& text, RtMode* mode);

struct RtReport {
  bool memory_locked = false, fifo = false, pinned = false;
  std::string missing;  // what kTry could not get, "" if nothing
};

Status setup_realtime(RtMode mode, int cpu, int priority, RtReport* report);

}  // namespace i2a::control
