// SpscMailbox<T, N>: a fixed ring of N slots handing T values from one
// producer thread (the inference side) to one consumer (the 1 kHz loop)
// without locks. The producer fills a slot in place and publishes it with
// a release store; the consumer sees it with an acquire load, copies or
// uses it, and frees it. Neither side ever waits: a full ring refuses the
// write, an empty one returns nullptr.
//
// The slots live inside the object (no allocation). T must be trivially
// copyable-ish plain data; the chunk (control/chunk.h) is.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>

namespace i2a::control {

template <typename T, size_t N>
class SpscMailbox {
  static_assert(N >= 2 && (N & (N - 1)) == 0, "N must be a power of two");

 public:
  // Producer: a slot to fill, or nullptr when the consumer has not freed
  // one yet. The slot is not visible until publish().
  T* begin_write() noexcept {
    const uint64_t head = head_.load(std::memory_order_relaxed);
    if (head - tail_.load(std::memory_order_acquire) >= N) return nullptr;
    return &slots_[head & (N - 1)];
  }
  void publish() noexcept { head_.store(head_.load(std::memory_order_relaxed) + 1, std::memory_order_release); }

  // Consumer: the oldest published slot, or nullptr. Valid until pop().
  const T* front() const noexcept {
    const uint64_t tail = tail_.load(std::memory_order_relaxed);
    if (tail == head_.load(std::memory_order_acquire)) return nullptr;
    return &slots_[tail & (N - 1)];
  }
  void pop() noexcept { tail_.store(tail_.load(std::memory_order_relaxed) + 1, std::memory_order_release); }

  // Either side: how many are published and not yet popped (a snapshot).
  size_t size() const noexcept {
    return static_cast<size_t>(head_.load(std::memory_order_acquire) - tail_.load(std::memory_order_acquire));
  }

 private:
  // Head and tail on their own cache lines: the two threads write one each.
  alignas(64) std::atomic<uint64_t> head_{0};
  alignas(64) std::atomic<uint64_t> tail_{0};
  alignas(64) std::array<T, N> slots_{};
};

}  // namespace i2a::control
