#include "control/realtime_setup.h"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstring>

namespace i2a::control {

Status parse_rt_mode(const std::string& text, RtMode* mode) {
  if (text == "enforce") {
    *mode = RtMode::kEnforce;
  } else if (text == "try") {
    *mode = RtMode::kTry;
  } else if (text == "off") {
    *mode = RtMode::kOff;
  } else {
    return Status::error("--rt: expected enforce, try or off, got '" + text + "'");
  }
  return Status::ok();
}

namespace {
// Touches this much stack so that its pages are resident (and locked).
void prefault_stack() {
  volatile char buffer[256 * 1024];
  for (size_t i = 0; i < sizeof(buffer); i += 4096) buffer[i] = 0;
}
}  // namespace

Status setup_realtime(RtMode mode, int cpu, int priority, RtReport* report) {
  *report = RtReport{};
  if (mode == RtMode::kOff) return Status::ok();
  auto missing = [&](const std::string& what, int error) {
    if (!report->missing.empty()) report->missing += "; ";
    report->missing += what + " (" + std::strerror(error) + ")";
  };
  if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
    report->memory_locked = true;
    prefault_stack();
  } else {
    missing("mlockall", errno);
  }
  sched_param param{};
  param.sched_priority = priority;
  if (const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param); rc == 0) {
    report->fifo = true;
  } else {
    missing("SCHED_FIFO priority " + std::to_string(priority), rc);
  }
  if (cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(cpu, &set);
    if (const int rc = pthread_setaffinity_np(pthread_self(), sizeof(set), &set); rc == 0) {
      report->pinned = true;
    } else {
      missing("affinity to CPU " + std::to_string(cpu), rc);
    }
  } else {
    report->pinned = true;
  }
  if (mode == RtMode::kEnforce && !report->missing.empty()) {
    return Status::error("--rt enforce: real-time set-up failed: " + report->missing);
  }
  return Status::ok();
}

}  // namespace i2a::control
