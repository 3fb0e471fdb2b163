// Proof that the 1 kHz tick allocates nothing, takes no lock and makes no
// system call other than the clock's: the loop runs on the simulator,
// paced in real time by MonotonicPacer (clock_nanosleep), for 1.5 s while
// the main thread plays the inference side and hands over chunks
// (keyposes and trajectories, so switches, blends and the watchdog's
// brake all happen inside the window). In the real-time thread only:
//   - a counting allocator (malloc family and operator new) counts every
//     allocation;
//   - interposed pthread_mutex_lock / trylock count every lock;
//   - a seccomp filter installed on that thread allows clock_nanosleep
//     and clock_gettime and reports every other system call to a
//     supervisor thread (SECCOMP_RET_USER_NOTIF), which counts it and lets
//     it continue.
// Everything must be zero (the counters: tests/common/counting_allocator.h,
// t_counting in that thread). Under ASan / TSan the sanitizer owns malloc
// and makes its own system calls: the test skips.
#include <gtest/gtest.h>

#include <linux/audit.h>
#include <linux/filter.h>
#include <linux/seccomp.h>
#include <poll.h>
#include <pthread.h>
#include <sys/ioctl.h>
#include <sys/prctl.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <thread>
#include <vector>

#include "control/chunk_planner.h"
#include "control/control_loop.h"
#include "control/monotonic_pacer.h"
#include "robot/franka_model.h"
#include "targets/sim/sim_target.h"
#include "tests/common/counting_allocator.h"

namespace i2a::control {
namespace {

using robot::JointVector;

// Counts the system calls of one thread: its seccomp filter hands every
// call but the clock's to this supervisor, which notes it and lets it run.
class SyscallSupervisor {
 public:
  std::atomic<bool> window{false};
  std::atomic<long> in_window{0};
  std::array<std::atomic<long>, 512> by_number{};

  // In the thread to supervise: installs the filter, returns the listener fd.
  static int install_filter() {
#if defined(__x86_64__)
    constexpr unsigned kArch = AUDIT_ARCH_X86_64;
#elif defined(__aarch64__)
    constexpr unsigned kArch = AUDIT_ARCH_AARCH64;
#else
    return -1;
#endif
    sock_filter filter[] = {
        BPF_STMT(BPF_LD | BPF_W | BPF_ABS, offsetof(seccomp_data, arch)),
        BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, kArch, 1, 0),
        BPF_STMT(BPF_RET | BPF_K, SECCOMP_RET_ALLOW),
        BPF_STMT(BPF_LD | BPF_W | BPF_ABS, offsetof(seccomp_data, nr)),
        BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, SYS_clock_nanosleep, 0, 1),
        BPF_STMT(BPF_RET | BPF_K, SECCOMP_RET_ALLOW),
        BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, SYS_clock_gettime, 0, 1),
        BPF_STMT(BPF_RET | BPF_K, SECCOMP_RET_ALLOW),
        BPF_STMT(BPF_RET | BPF_K, SECCOMP_RET_USER_NOTIF),
    };
    sock_fprog program{static_cast<unsigned short>(sizeof(filter) / sizeof(filter[0])), filter};
    if (prctl(PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0) != 0) return -1;
    return static_cast<int>(
        syscall(SYS_seccomp, SECCOMP_SET_MODE_FILTER, SECCOMP_FILTER_FLAG_NEW_LISTENER, &program));
  }

  void serve(int fd, const std::atomic<bool>& stop) {
    while (!stop.load()) {
      pollfd p{fd, POLLIN, 0};
      if (poll(&p, 1, 20) <= 0 || (p.revents & POLLIN) == 0) {
        if (p.revents & (POLLHUP | POLLERR)) return;
        continue;
      }
      seccomp_notif request{};
      if (ioctl(fd, SECCOMP_IOCTL_NOTIF_RECV, &request) != 0) continue;
      if (window.load()) {
        in_window.fetch_add(1);
        by_number[request.data.nr < 512 ? request.data.nr : 511].fetch_add(1);
      }
      seccomp_notif_resp response{};
      response.id = request.id;
      response.flags = SECCOMP_USER_NOTIF_FLAG_CONTINUE;
      ioctl(fd, SECCOMP_IOCTL_NOTIF_SEND, &response);
    }
  }
};

// The counters can fail: this thread's allocation and locks are counted,
// another thread's are not while only this one counts.
TEST(RealtimeTick, CountersSeeThisThreadsAllocationsAndLocksOnly) {
#if !I2A_COUNTING_ALLOCATOR
  GTEST_SKIP() << "sanitizer build: the sanitizer owns malloc";
#else
  pthread_mutex_t mutex = PTHREAD_MUTEX_INITIALIZER;
  std::atomic<bool> counting{false}, other_done{false};
  std::thread other([&] {
    while (!counting.load()) std::this_thread::yield();
    void* volatile m = std::malloc(10);  // volatile: the allocation cannot be optimised away
    pthread_mutex_lock(&mutex);
    pthread_mutex_unlock(&mutex);
    std::free(m);
    other_done.store(true);
  });
  g_allocations.store(0);
  g_locks.store(0);
  t_counting = true;
  counting.store(true);
  while (!other_done.load()) std::this_thread::yield();
  const long others_allocations = g_allocations.load(), others_locks = g_locks.load();
  void* volatile m = std::malloc(10);
  pthread_mutex_lock(&mutex);
  pthread_mutex_unlock(&mutex);
  if (pthread_mutex_trylock(&mutex) == 0) pthread_mutex_unlock(&mutex);
  t_counting = false;
  std::free(m);
  other.join();
  EXPECT_EQ(others_allocations, 0) << "another thread's allocation was counted";
  EXPECT_EQ(others_locks, 0) << "another thread's lock was counted";
  EXPECT_EQ(g_allocations.load(), 1);
  EXPECT_EQ(g_locks.load(), 2);  // lock and trylock
#endif
}

// Counting covers the whole run(): pacer, simulator and loop.
TEST(RealtimeTick, NoAllocationLockOrSystemCallButTheClock) {
#if !I2A_COUNTING_ALLOCATOR
  GTEST_SKIP() << "sanitizer build: the sanitizer owns malloc and makes its own system calls";
#else
  targets::SimConfig sim_config;
  MonotonicPacer pacer;
  sim_config.pacer = &pacer;
  sim_config.max_missed_ticks = 1000000;  // a VM stall is not what is counted here
  targets::SimTarget sim(sim_config);
  LoopConfig loop_config;
  loop_config.heartbeat_timeout_ticks = 150;
  auto loop = std::make_unique<ControlLoop>(loop_config);
  PlannerConfig planner_config;
  planner_config.lead_ticks = 100;  // this thread is not real-time: tolerate it being late
  auto planner = std::make_unique<ChunkPlanner>(*loop, planner_config);

  SyscallSupervisor supervisor;
  std::atomic<int> listener{-2};
  std::atomic<bool> stop_supervisor{false};
  std::atomic<int64_t> rt_ticks{0};
  std::atomic<bool> rt_done{false};
  targets::TargetError error = targets::TargetError::kNone;

  class Counted final : public targets::TickHandler {
   public:
    Counted(ControlLoop& l, std::atomic<int64_t>& t) : loop(l), ticks(t) {}
    targets::JointCommand on_tick(const targets::RobotState& s, int elapsed) noexcept override {
      ticks.store(ticks.load(std::memory_order_relaxed) + elapsed, std::memory_order_relaxed);
      targets::JointCommand c = loop.on_tick(s, elapsed);
      c.motion_finished = ticks.load(std::memory_order_relaxed) >= 1500;
      return c;
    }
    ControlLoop& loop;
    std::atomic<int64_t>& ticks;
  } handler(*loop, rt_ticks);

  g_allocations.store(0);
  g_locks.store(0);
  std::thread rt([&] {
    const int fd = SyscallSupervisor::install_filter();
    listener.store(fd);
    if (fd < 0) return;
    while (!supervisor.window.load()) {
    }
    pacer.start();
    t_counting = true;
    error = sim.run(handler);
    t_counting = false;
    supervisor.window.store(false);  // the thread's own exit is not the tick's
    rt_done.store(true);
  });
  while (listener.load() == -2) std::this_thread::yield();
  if (listener.load() < 0) {
    rt.join();
    GTEST_SKIP() << "seccomp user notification not available here";
  }
  std::thread supervisor_thread([&] { supervisor.serve(listener.load(), stop_supervisor); });
  supervisor.window.store(true);

  // The inference side: a keypose, a trajectory chunk that blends into it,
  // then silence (the watchdog brakes), then a keypose from rest.
  const JointVector start = robot::kReadyPose;
  JointVector a = start;
  a[0] += 0.5;
  JointVector b = a, c = a;
  b[1] += 0.3;
  c[3] += 0.2;
  // Never waits for a loop that has ended (an error stops the motion early)
  // nor for longer than the run should take.
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  auto wait_tick = [&](int64_t t) {
    while (rt_ticks.load(std::memory_order_relaxed) < t && !rt_done.load() &&
           std::chrono::steady_clock::now() < give_up) {
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
  };
  SubmitResult r;
  wait_tick(5);
  loop->heartbeat();
  EXPECT_TRUE(planner->submit(std::span<const JointVector>(&a, 1), 5, start, &r).is_ok());
  for (int64_t t = 10; t < 300; t += 10) {
    wait_tick(t);
    loop->heartbeat();
  }
  const std::vector<JointVector> trajectory = {b, c, start};
  EXPECT_TRUE(planner->submit(trajectory, 300, a, &r).is_ok());
  wait_tick(1000);  // no heartbeat since 0.3 s: braked
  for (int64_t t = 1000; t < 1500; t += 10) {
    if (t == 1100) {
      const LoopStatus status = loop->status();
      const Status st = planner->submit(std::span<const JointVector>(&start, 1), t, status.hold_q, &r);
      EXPECT_TRUE(st.is_ok()) << st.message();
    }
    wait_tick(t);
    loop->heartbeat();
  }
  rt.join();
  stop_supervisor.store(true);
  supervisor_thread.join();
  close(listener.load());

  EXPECT_EQ(error, targets::TargetError::kNone) << targets::target_error_name(error);
  // Real time on a shared VM (and beside other tests): a stall may jump a
  // chunk's switch tick (it is then dropped as stale, also a path of the
  // tick); the counts below are what must hold whatever the timing.
  EXPECT_GE(loop->counters().chunks_switched.load() + loop->counters().chunks_stale.load(), 1)
      << "switched " << loop->counters().chunks_switched.load() << ", stale " << loop->counters().chunks_stale.load()
      << ", mismatched " << loop->counters().chunks_mismatched.load() << ", brakes " << loop->counters().brakes.load();
  EXPECT_EQ(g_allocations.load(), 0) << "allocations in the real-time thread";
  EXPECT_EQ(g_locks.load(), 0) << "mutex locks in the real-time thread";
  std::string calls;
  for (size_t nr = 0; nr < supervisor.by_number.size(); ++nr) {
    if (supervisor.by_number[nr].load() > 0) calls += " #" + std::to_string(nr) + "x" + std::to_string(supervisor.by_number[nr].load());
  }
  EXPECT_EQ(supervisor.in_window.load(), 0) << "system calls other than the clock's:" << calls;
  std::printf("real-time thread: %lld wake-ups, %lld missed ticks (%lld overruns); %ld allocations, %ld locks, %ld other system calls\n",
              static_cast<long long>(pacer.ticks()), static_cast<long long>(pacer.missed_ticks()),
              static_cast<long long>(pacer.overruns()), g_allocations.load(), g_locks.load(), supervisor.in_window.load());
#endif
}

}  // namespace
}  // namespace i2a::control
