// The lock-free handoff under threads (run under TSan in CI):
//   - SpscMailbox: a producer writes 20000 values with a checksum while the
//     consumer reads; every value arrives once, in order, intact;
//   - ChunkPlanner -> ControlLoop across threads: the loop runs in real
//     time on the simulator in one thread, the planner submits keyposes
//     and trajectories from another, the status seqlock is read
//     concurrently; the simulator accepts every command.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

#include "control/chunk_planner.h"
#include "control/control_loop.h"
#include "control/monotonic_pacer.h"
#include "control/spsc_mailbox.h"
#include "robot/franka_model.h"
#include "targets/sim/sim_target.h"

namespace i2a::control {
namespace {

using robot::JointVector;

struct Payload {
  uint64_t sequence = 0;
  std::array<uint64_t, 64> data{};
  uint64_t checksum = 0;
};

TEST(Handoff, MailboxDeliversEveryValueOnceInOrderIntact) {
  auto mailbox = std::make_unique<SpscMailbox<Payload, 8>>();
  constexpr uint64_t kCount = 20000;
  std::thread producer([&] {
    for (uint64_t i = 1; i <= kCount;) {
      Payload* slot = mailbox->begin_write();
      if (slot == nullptr) {
        std::this_thread::yield();
        continue;
      }
      slot->sequence = i;
      uint64_t sum = i;
      for (size_t k = 0; k < slot->data.size(); ++k) {
        slot->data[k] = i * 1315423911u + k;
        sum ^= slot->data[k];
      }
      slot->checksum = sum;
      mailbox->publish();
      ++i;
    }
  });
  uint64_t expected = 1, corrupt = 0;
  while (expected <= kCount) {
    const Payload* p = mailbox->front();
    if (p == nullptr) {
      std::this_thread::yield();
      continue;
    }
    uint64_t sum = p->sequence;
    for (uint64_t x : p->data) sum ^= x;
    if (p->sequence != expected || sum != p->checksum) ++corrupt;
    mailbox->pop();
    ++expected;
  }
  producer.join();
  EXPECT_EQ(corrupt, 0u);
  EXPECT_EQ(mailbox->size(), 0u);
}

TEST(Handoff, PlannerAndLoopInTwoThreads) {
  MonotonicPacer pacer;
  targets::SimConfig sim_config;
  sim_config.pacer = &pacer;
  // This shares 2 cores with builds and sanitizers: a stall of 20 ms is
  // not what is tested here (see rt-bench), the threads are.
  sim_config.max_missed_ticks = 1000000;
  targets::SimTarget sim(sim_config);
  auto loop = std::make_unique<ControlLoop>(LoopConfig{});
  auto planner = std::make_unique<ChunkPlanner>(*loop, PlannerConfig{});
  std::atomic<bool> done{false};
  targets::TargetError error = targets::TargetError::kNone;

  class Finishing final : public targets::TickHandler {
   public:
    Finishing(ControlLoop& l, std::atomic<bool>& d) : loop(l), done(d) {}
    targets::JointCommand on_tick(const targets::RobotState& s, int elapsed) noexcept override {
      targets::JointCommand c = loop.on_tick(s, elapsed);
      if (done.load(std::memory_order_acquire)) loop.request_finish();
      return c;
    }
    ControlLoop& loop;
    std::atomic<bool>& done;
  } handler(*loop, done);

  std::thread rt([&] {
    pacer.start();
    error = sim.run(handler);
  });
  while (loop->status().tick < 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  const JointVector home = robot::kReadyPose;
  int published = 0;
  for (int round = 0; round < 12; ++round) {
    loop->heartbeat();
    const LoopStatus status = loop->status();
    if (status.mode == ControlMode::kBrake) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
      continue;
    }
    std::vector<JointVector> waypoints;
    for (int i = 1; i <= (round % 3 == 0 ? 1 : 5); ++i) {
      JointVector q = home;
      q[0] += 0.05 * i * (round % 2 == 0 ? 1 : -1);
      q[3] += 0.03 * i;
      waypoints.push_back(q);
    }
    SubmitResult r;
    const Status st = planner->submit(waypoints, status.tick, status.hold_q, &r);
    EXPECT_TRUE(st.is_ok()) << st.message();
    published += r.id != 0 ? 1 : 0;
    for (int k = 0; k < 8; ++k) {
      loop->heartbeat();
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  done.store(true, std::memory_order_release);
  rt.join();
  EXPECT_EQ(error, targets::TargetError::kNone) << targets::target_error_name(error);
  EXPECT_GT(published, 6);
  EXPECT_GT(loop->counters().chunks_switched.load(), 0);
}

}  // namespace
}  // namespace i2a::control
