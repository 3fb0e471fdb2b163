// One 64-byte-aligned arena per Engine, sized and planned at prepare time.
//
// ArenaPlanner places named buffers by lifetime (TFLite Micro's greedy
// planner, simplified): each request has a byte size and a closed interval
// [first_phase, last_phase] of phases in which it is live; buffers whose
// intervals overlap never share bytes, others may. Placement is greedy,
// largest first, at the lowest 64-aligned offset that does not collide with
// an already placed, simultaneously live buffer. The plan is deterministic.
//
// Arena owns the single allocation (made once, in Engine::prepare); after
// that nothing in an inference allocates. Buffers are addressed by offset.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/status.h"

namespace i2a::runtime {

constexpr size_t kArenaAlignment = 64;
inline size_t align_up(size_t n, size_t a = kArenaAlignment) { return (n + a - 1) / a * a; }

using BufferId = uint32_t;

struct BufferRequest {
  std::string name;  // for reports and overlap errors
  size_t bytes = 0;
  int first_phase = 0;
  int last_phase = 0;
};

class ArenaPlanner {
 public:
  BufferId request(std::string name, size_t bytes, int first_phase, int last_phase);
  // Places every request; returns the total arena size in bytes.
  size_t plan();
  size_t offset(BufferId id) const { return offsets_[id]; }
  const std::vector<BufferRequest>& requests() const { return requests_; }
  // Error naming the first two simultaneously live, overlapping buffers of
  // this plan, if any (Engine::prepare runs it on every plan).
  Status check_no_live_overlap() const { return check_plan(requests_, offsets_); }
  static Status check_plan(const std::vector<BufferRequest>& requests, const std::vector<size_t>& offsets);

 private:
  std::vector<BufferRequest> requests_;
  std::vector<size_t> offsets_;
};

class Arena {
 public:
  static Result<std::unique_ptr<Arena>> create(size_t bytes);
  ~Arena();
  Arena(const Arena&) = delete;
  Arena& operator=(const Arena&) = delete;

  uint8_t* base() const { return base_; }
  size_t size() const { return size_; }
  template <typename T>
  T* at(size_t offset) const {
    return reinterpret_cast<T*>(base_ + offset);
  }

 private:
  Arena() = default;
  uint8_t* base_ = nullptr;
  size_t size_ = 0;
};

}  // namespace i2a::runtime
