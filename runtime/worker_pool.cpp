#include "runtime/worker_pool.h"

#include <system_error>

namespace i2a::runtime {
namespace {

inline void cpu_relax() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#elif defined(__aarch64__)
  asm volatile("yield");
#endif
}

// Spins this many polls (tens of microseconds) before sleeping on the futex:
// a head call issues hundreds of short parallel regions and a futex wake-up
// costs microseconds, but on a busy machine spinning longer only steals the
// core the other thread needs.
constexpr int kSpinPolls = 2000;

// Sleeps on the value last seen, not on an expected one: done_ skips the
// epochs whose part the caller ran itself, so "wait while done_ is
// epoch - 1" returned at once when done_ was older still, and the caller
// spun at full speed on the core the worker needed (under qemu-user, where
// the worker is slow, the engine's tests took minutes instead of seconds).
template <typename Pred>
void spin_then_wait(const std::atomic<uint32_t>& a, Pred done) {
  for (int i = 0; i < kSpinPolls; ++i) {
    if (done()) return;
    cpu_relax();
  }
  for (;;) {
    const uint32_t seen = a.load(std::memory_order_acquire);
    if (done()) return;
    a.wait(seen, std::memory_order_acquire);
  }
}

}  // namespace

Result<std::unique_ptr<WorkerPool>> WorkerPool::create(int threads) {
  if (threads != 1 && threads != 2) {
    return Status::error("threads: expected 1 or 2, got " + std::to_string(threads));
  }
  std::unique_ptr<WorkerPool> pool(new WorkerPool());
  pool->threads_ = threads;
  if (threads == 2) {
    try {
      pool->worker_ = std::thread([p = pool.get()] { p->worker_loop(); });
    } catch (const std::system_error& e) {
      return Status::error(std::string("threads: cannot start the worker thread: ") + e.what());
    }
  }
  return pool;
}

WorkerPool::~WorkerPool() {
  if (worker_.joinable()) {
    stop_.store(true, std::memory_order_release);
    epoch_.fetch_add(1, std::memory_order_release);
    epoch_.notify_one();
    worker_.join();
  }
}

void WorkerPool::dispatch(Task task, void* ctx) {
  // task_/ctx_ are only read by a worker that won the claim of this epoch,
  // and this function does not return (so cannot overwrite them) before that
  // worker reports done: no data race.
  task_ = task;
  ctx_ = ctx;
  const uint32_t epoch = epoch_.fetch_add(1, std::memory_order_release) + 1;
  epoch_.notify_one();
  task(ctx, 0, 2);
  uint32_t expected = epoch - 1;
  if (claimed_.compare_exchange_strong(expected, epoch, std::memory_order_acq_rel)) {
    task(ctx, 1, 2);  // the worker has not started: run its part here
    return;
  }
  spin_then_wait(done_, [&] { return done_.load(std::memory_order_acquire) == epoch; });
}

void WorkerPool::worker_loop() {
  uint32_t seen = 0;
  for (;;) {
    spin_then_wait(epoch_, [&] { return epoch_.load(std::memory_order_acquire) != seen; });
    seen = epoch_.load(std::memory_order_acquire);
    if (stop_.load(std::memory_order_acquire)) return;
    uint32_t expected = seen - 1;
    if (!claimed_.compare_exchange_strong(expected, seen, std::memory_order_acq_rel)) continue;
    task_(ctx_, 1, 2);
    done_.store(seen, std::memory_order_release);
    done_.notify_one();
  }
}

}  // namespace i2a::runtime
