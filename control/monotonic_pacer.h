// MonotonicPacer: the 1 kHz clock for targets without one (the simulator,
// CAN). clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME) to absolute
// deadlines, so a late wake-up never shifts the schedule. A wake-up more
// than one period late is an overrun: the periods that passed are
// returned as elapsed ticks (the loop advances its trajectory by them and
// the target counts them as missed), and the next deadline is the first
// one still ahead. Wake-up latency (now - deadline) goes into a fixed
// histogram. The only system calls are clock_nanosleep and clock_gettime
// (vDSO).
#pragma once

#include <cstdint>
#include <ctime>

#include "control/latency_histogram.h"
#include "targets/common/robot_target.h"

namespace i2a::control {

class MonotonicPacer final : public targets::TickPacer {
 public:
  explicit MonotonicPacer(int64_t period_ns = 1000000) : period_ns_(period_ns) {}

  // Starts the schedule: the first deadline is one period from now.
  void start() noexcept;
  int wait_next_tick() noexcept override;

  const LatencyHistogram& latency() const noexcept { return latency_; }
  int64_t overruns() const noexcept { return overruns_; }
  int64_t missed_ticks() const noexcept { return missed_; }
  int64_t longest_stall_ns() const noexcept { return longest_stall_ns_; }
  int64_t ticks() const noexcept { return ticks_; }

  static int64_t now_ns() noexcept;

 private:
  int64_t period_ns_;
  int64_t deadline_ns_ = 0;
  bool started_ = false;
  LatencyHistogram latency_;
  int64_t overruns_ = 0, missed_ = 0, longest_stall_ns_ = 0, ticks_ = 0;
};

}  // namespace i2a::control
