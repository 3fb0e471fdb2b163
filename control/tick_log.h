// TickLog: the last N ticks of the loop in a fixed ring, written on every
// tick (plain stores, no allocation, no I/O) and dumped to a file only
// after the motion has stopped, for the error report.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>

#include "common/status.h"
#include "robot/joint_types.h"

namespace i2a::control {

struct TickRecord {
  int64_t tick = 0;
  int elapsed = 0;          // periods since the previous tick (> 1: missed ticks)
  uint64_t chunk_id = 0;    // trajectory being followed (0: hold)
  uint8_t mode = 0;         // ControlMode
  uint8_t limited = 0;      // 1 when the rate limiter changed the command
  uint8_t dropped = 0;      // 1 when the state showed the last command dropped (not applied)
  robot::JointVector q{};   // measured
  robot::JointVector q_c{};  // commanded
  robot::JointVector dq_c{};  // commanded velocity (trajectory)
};

// Writes `records` (oldest first) as CSV: a comment with `reason` and how
// many of `total` ticks are kept, a header, one row per tick. After the
// stop only (allocates, does I/O).
Status write_tick_csv(const std::string& path, const std::string& reason, std::span<const TickRecord> records,
                      int64_t total);

class TickLog {
 public:
  static constexpr int kCapacity = 2048;

  void record(const TickRecord& r) noexcept {
    records_[static_cast<size_t>(next_ % kCapacity)] = r;
    ++next_;
  }
  int64_t total() const noexcept { return next_; }
  int size() const noexcept { return next_ < kCapacity ? static_cast<int>(next_) : kCapacity; }
  // i = 0 is the oldest kept record.
  const TickRecord& at(int i) const noexcept {
    const int64_t first = next_ - size();
    return records_[static_cast<size_t>((first + i) % kCapacity)];
  }
  void clear() noexcept { next_ = 0; }

  // Writes the kept ticks as CSV (after the stop; allocates and does I/O).
  Status write_csv(const std::string& path, const std::string& reason) const;

 private:
  std::array<TickRecord, kCapacity> records_{};
  int64_t next_ = 0;
};

}  // namespace i2a::control
