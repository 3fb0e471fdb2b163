// WorkerPool: the caller's thread plus at most one worker thread (the robot PC
// has two cores), for fork-join data parallelism inside an inference.
//
// run(fn) calls fn(part, parts) for part = 0..parts-1 and returns when all
// parts are done. The caller runs part 0; part 1 goes to whichever thread
// claims it first (one compare-exchange on the epoch): the worker, or the
// caller itself if the worker has not woken up by then, so a descheduled
// worker (an oversubscribed machine) never stalls an inference. The handoff
// uses only atomics (release/acquire epoch, claim and done counters),
// spinning briefly and then C++20 atomic wait/notify (a futex): no mutex, no
// allocation, so run() is safe on the inference hot path. Callers split work
// by output elements, never inside a reduction, and index per-part scratch
// by part (not by thread), so results do not depend on which thread ran what
// or on the number of threads. Not reentrant: one run() at a time per pool.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <thread>

#include "common/status.h"

namespace i2a::runtime {

class WorkerPool {
 public:
  // threads must be 1 or 2; the worker (if any) starts here.
  static Result<std::unique_ptr<WorkerPool>> create(int threads);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  int threads() const { return threads_; }

  template <typename F>
  void run(F& fn) {
    if (threads_ == 1) {
      fn(0, 1);
      return;
    }
    dispatch(&trampoline<F>, &fn);
  }

 private:
  using Task = void (*)(void* ctx, int part, int parts);
  template <typename F>
  static void trampoline(void* ctx, int part, int parts) {
    (*static_cast<F*>(ctx))(part, parts);
  }

  WorkerPool() = default;
  void dispatch(Task task, void* ctx);
  void worker_loop();

  int threads_ = 1;
  Task task_ = nullptr;  // published by the release store of epoch_
  void* ctx_ = nullptr;
  std::atomic<uint32_t> epoch_{0};    // dispatches published
  std::atomic<uint32_t> claimed_{0};  // last epoch whose part 1 was claimed
  std::atomic<uint32_t> done_{0};     // last epoch whose part 1 the worker finished
  std::atomic<bool> stop_{false};
  std::thread worker_;
};

}  // namespace i2a::runtime
