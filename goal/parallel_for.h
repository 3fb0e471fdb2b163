// parallel_for: static split of [0, n) into `threads` contiguous ranges, the
// last one run on the calling thread. Work functions write only to their own
// index range, so results are identical for any thread count; reductions
// are left to the caller, done serially in index order.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <thread>
#include <vector>

namespace i2a::goal {

template <typename Fn>
void parallel_for(size_t n, int threads, Fn&& fn) {
  const size_t t = static_cast<size_t>(std::clamp(threads, 1, 64));
  // Below about a thousand items a thread costs more than it saves.
  if (t == 1 || n < 1024) {
    fn(size_t{0}, n);
    return;
  }
  std::vector<std::thread> workers;
  workers.reserve(t - 1);
  const size_t chunk = (n + t - 1) / t;
  for (size_t k = 0; k + 1 < t; ++k) {
    const size_t b = std::min(n, k * chunk), e = std::min(n, (k + 1) * chunk);
    workers.emplace_back([&fn, b, e] { fn(b, e); });
  }
  fn(std::min(n, (t - 1) * chunk), n);
  for (std::thread& w : workers) w.join();
}

// Runs fn(i) for every task i in [0, n) on up to `threads` threads (tasks
// here are coarse: one hypothesis each). Each thread takes the next task
// not yet taken, so that a few long tasks (refinements that start far off)
// do not leave a thread idle behind a fixed split; which thread runs a task
// changes nothing, because each task must write only its own outputs.
template <typename Fn>
void parallel_tasks(size_t n, int threads, Fn&& fn) {
  const size_t t = std::min(static_cast<size_t>(std::clamp(threads, 1, 64)), std::max<size_t>(n, 1));
  if (t <= 1) {
    for (size_t i = 0; i < n; ++i) fn(i);
    return;
  }
  std::atomic<size_t> next{0};
  const auto run = [&fn, &next, n] {
    for (size_t i = next.fetch_add(1, std::memory_order_relaxed); i < n; i = next.fetch_add(1, std::memory_order_relaxed)) fn(i);
  };
  std::vector<std::thread> workers;
  workers.reserve(t - 1);
  for (size_t k = 1; k < t; ++k) workers.emplace_back(run);
  run();
  for (std::thread& w : workers) w.join();
}

}  // namespace i2a::goal
