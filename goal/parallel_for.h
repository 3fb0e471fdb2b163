// parallel_for: static split of [0, n) into `threads` contiguous ranges, the
// last one run on the calling thread. Work functions write only to their own
// index range, so results are identical for any thread count; reductions
// are left to the caller, done serially in index order.
#pragma once

#include <algorithm>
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

// Runs fn(i) for every task i in [0, n), tasks split into `threads`
// contiguous blocks regardless of n (tasks here are coarse: one hypothesis
// each). Each task must write only its own outputs.
template <typename Fn>
void parallel_tasks(size_t n, int threads, Fn&& fn) {
  const size_t t = std::min(static_cast<size_t>(std::clamp(threads, 1, 64)), std::max<size_t>(n, 1));
  const auto run = [&fn](size_t b, size_t e) {
    for (size_t i = b; i < e; ++i) fn(i);
  };
  if (t <= 1) {
    run(0, n);
    return;
  }
  std::vector<std::thread> workers;
  workers.reserve(t - 1);
  const size_t chunk = (n + t - 1) / t;
  for (size_t k = 1; k < t; ++k) workers.emplace_back(run, std::min(n, k * chunk), std::min(n, (k + 1) * chunk));
  run(0, std::min(n, chunk));
  for (std::thread& w : workers) w.join();
}

}  // namespace i2a::goal
