#include "control/monotonic_pacer.h"

#include <cerrno>

namespace i2a::control {

int64_t MonotonicPacer::now_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

void MonotonicPacer::start() noexcept {
  deadline_ns_ = now_ns() + period_ns_;
  started_ = true;
}

int MonotonicPacer::wait_next_tick() noexcept {
  if (!started_) start();
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(deadline_ns_ / 1000000000);
  ts.tv_nsec = static_cast<long>(deadline_ns_ % 1000000000);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
  const int64_t now = now_ns();
  const int64_t late = now - deadline_ns_;
  latency_.add(late);
  ++ticks_;
  // Periods that have fully passed since the deadline: missed ticks.
  const int64_t missed = late > 0 ? late / period_ns_ : 0;
  if (missed > 0) {
    ++overruns_;
    missed_ += missed;
    if (late > longest_stall_ns_) longest_stall_ns_ = late;
  }
  deadline_ns_ += (missed + 1) * period_ns_;
  return static_cast<int>(missed + 1);
}

}  // namespace i2a::control
