// The fork-join pool: every part runs exactly once per run(), on two
// distinct threads for threads = 2, over many back-to-back handoffs.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "runtime/worker_pool.h"

namespace i2a::runtime {
namespace {

TEST(WorkerPool, RunsEveryPartOnce) {
  for (int threads : {1, 2}) {
    auto pool = WorkerPool::create(threads);
    ASSERT_TRUE(pool.is_ok());
    std::atomic<int> calls[2] = {0, 0};
    for (int iter = 0; iter < 20000; ++iter) {
      auto task = [&](int part, int parts) {
        EXPECT_EQ(parts, threads);
        calls[part].fetch_add(1, std::memory_order_relaxed);
      };
      pool.value()->run(task);
    }
    EXPECT_EQ(calls[0].load(), 20000);
    EXPECT_EQ(calls[1].load(), threads == 2 ? 20000 : 0);
  }
}

TEST(WorkerPool, TheWorkerRunsPartOneWhileTheCallerIsBusy) {
  auto pool = WorkerPool::create(2);
  ASSERT_TRUE(pool.is_ok());
  for (int iter = 0; iter < 20; ++iter) {
    std::atomic<bool> started{false};
    std::thread::id part1_thread;
    auto task = [&](int part, int) {
      if (part == 1) {
        part1_thread = std::this_thread::get_id();
        started.store(true);
        return;
      }
      // Part 0 (the caller) waits, with a timeout, until part 1 has started:
      // only the worker can start it meanwhile.
      const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(2);
      while (!started.load() && std::chrono::steady_clock::now() < deadline) std::this_thread::yield();
    };
    pool.value()->run(task);
    EXPECT_TRUE(started.load());
    EXPECT_NE(part1_thread, std::this_thread::get_id()) << "iteration " << iter;
  }
}

TEST(WorkerPool, TheCallerTakesOverPartOneFromASleepingWorker) {
  // The worker sleeps on its futex after a pause; the next run() must still
  // complete (the caller claims part 1 if the worker is late).
  auto pool = WorkerPool::create(2);
  ASSERT_TRUE(pool.is_ok());
  for (int iter = 0; iter < 5; ++iter) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    int done[2] = {0, 0};
    auto task = [&](int part, int) { done[part] = 1; };
    pool.value()->run(task);
    EXPECT_EQ(done[0] + done[1], 2);
  }
}

TEST(WorkerPool, ResultsOfPartsAreVisibleAfterRun) {
  auto pool = WorkerPool::create(2);
  ASSERT_TRUE(pool.is_ok());
  std::vector<int> data(1000, 0);
  for (int iter = 1; iter <= 200; ++iter) {
    auto task = [&](int part, int parts) {
      for (size_t i = static_cast<size_t>(part); i < data.size(); i += static_cast<size_t>(parts)) data[i] = iter;
    };
    pool.value()->run(task);
    for (int v : data) ASSERT_EQ(v, iter);
  }
}

TEST(WorkerPool, RejectsUnsupportedThreadCounts) {
  for (int threads : {0, 3, -1}) {
    auto pool = WorkerPool::create(threads);
    ASSERT_FALSE(pool.is_ok());
    EXPECT_NE(pool.status().message().find("threads"), std::string::npos);
  }
}

}  // namespace
}  // namespace i2a::runtime
