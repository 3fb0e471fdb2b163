// A counting allocator (the pattern of tests/runtime/zero_allocation_test.cpp)
// proves that the CAN hot path allocates nothing: 2000 CanArm cycles, a
// 2000-tick CanRobotTarget motion and the simulated motors answering them
// (the counter is process-wide, so the motors' thread is counted too).
// Under ASan/TSan the sanitizer owns malloc; the counting tests then skip.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <new>

#include "targets/can/can_arm.h"
#include "targets/can/can_robot_target.h"
#include "tests/targets/can/sim_bus.h"

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define I2A_COUNTING_ALLOCATOR 0
#else
#define I2A_COUNTING_ALLOCATOR 1
#endif

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
inline void note_allocation() {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

#if I2A_COUNTING_ALLOCATOR
extern "C" {
void* __libc_malloc(size_t);
void* __libc_calloc(size_t, size_t);
void* __libc_realloc(void*, size_t);
void* __libc_memalign(size_t, size_t);
void __libc_free(void*);

void* malloc(size_t n) {
  note_allocation();
  return __libc_malloc(n);
}
void* calloc(size_t a, size_t b) {
  note_allocation();
  return __libc_calloc(a, b);
}
void* realloc(void* p, size_t n) {
  note_allocation();
  return __libc_realloc(p, n);
}
void* aligned_alloc(size_t alignment, size_t n) {
  note_allocation();
  return __libc_memalign(alignment, n);
}
int posix_memalign(void** out, size_t alignment, size_t n) {
  note_allocation();
  *out = __libc_memalign(alignment, n);
  return *out != nullptr ? 0 : 12;  // ENOMEM
}
void free(void* p) { __libc_free(p); }
}

void* operator new(size_t n) {
  note_allocation();
  void* p = __libc_malloc(n == 0 ? 1 : n);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
void* operator new[](size_t n) { return operator new(n); }
void* operator new(size_t n, std::align_val_t a) {
  note_allocation();
  void* p = __libc_memalign(static_cast<size_t>(a), n == 0 ? 1 : n);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
void* operator new[](size_t n, std::align_val_t a) { return operator new(n, a); }
void* operator new(size_t n, const std::nothrow_t&) noexcept {
  note_allocation();
  return __libc_malloc(n == 0 ? 1 : n);
}
void* operator new[](size_t n, const std::nothrow_t&) noexcept { return operator new(n, std::nothrow); }
void operator delete(void* p) noexcept { __libc_free(p); }
void operator delete[](void* p) noexcept { __libc_free(p); }
void operator delete(void* p, size_t) noexcept { __libc_free(p); }
void operator delete[](void* p, size_t) noexcept { __libc_free(p); }
void operator delete(void* p, std::align_val_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { __libc_free(p); }
void operator delete(void* p, size_t, std::align_val_t) noexcept { __libc_free(p); }
void operator delete[](void* p, size_t, std::align_val_t) noexcept { __libc_free(p); }
#endif

namespace i2a::can {
namespace {

TEST(CanZeroAllocation, CounterSeesAllocations) {
  if (!I2A_COUNTING_ALLOCATOR) GTEST_SKIP() << "counting allocator disabled under sanitizers";
  g_allocations.store(0);
  g_counting.store(true);
  void* m = std::malloc(10);
  auto* v = new int(3);
  g_counting.store(false);
  std::free(m);
  delete v;
  EXPECT_EQ(g_allocations.load(), 2);
}

TEST(CanZeroAllocation, ArmCycles) {
  if (!I2A_COUNTING_ALLOCATOR) GTEST_SKIP() << "counting allocator disabled under sanitizers";
  const ArmConfig c = testing::openarm_config();
  testing::SimBus bus(c);
  CanArm arm(c, bus.host());
  CanArmState s;
  ASSERT_TRUE(arm.enable(&s).is_ok());
  CanArmCommand cmd;
  for (size_t i = 0; i < arm.motor_count(); ++i) {
    const MotorConfig& m = i < c.joint_count ? c.joints[i].motor : c.gripper.motor;
    cmd.motors[i] = MitCommand{std::clamp(s.motors[i].q, m.min_rad, m.max_rad), 0.0, m.kp, m.kd, 0.0};
  }
  g_allocations.store(0);
  g_counting.store(true);
  bool ok = true;
  for (int t = 0; t < 2000 && ok; ++t) ok = arm.cycle(cmd, &s);
  arm.safe_stop();
  g_counting.store(false);
  EXPECT_TRUE(ok) << arm.fault().message.data();
  EXPECT_EQ(g_allocations.load(), 0);
}

class HoldHandler final : public targets::TickHandler {
 public:
  targets::JointCommand on_tick(const targets::RobotState& state, int) noexcept override {
    if (tick_ == 0) q0_ = state.q;
    targets::JointCommand c;
    for (int j = 0; j < robot::kArmDof; ++j) c.q[j] = q0_[j] + 0.02 * (1 - std::cos(tick_ * 1e-3 * 6.283));
    c.motion_finished = ++tick_ >= 2000;
    return c;
  }

 private:
  int tick_ = 0;
  robot::JointVector q0_{};
};

TEST(CanZeroAllocation, TargetMotion) {
  if (!I2A_COUNTING_ALLOCATOR) GTEST_SKIP() << "counting allocator disabled under sanitizers";
  const ArmConfig c = testing::openarm_config();
  testing::SimBus bus(c);
  CanTargetConfig tc;
  tc.arm = c;
  tc.transport = bus.host();
  auto target = CanRobotTarget::create(tc);
  ASSERT_TRUE(target.is_ok()) << target.status().message();
  HoldHandler h;
  g_allocations.store(0);
  g_counting.store(true);
  const targets::TargetError e = target.value()->run(h);
  g_counting.store(false);
  EXPECT_EQ(e, targets::TargetError::kNone) << target.value()->last_fault().message.data();
  EXPECT_EQ(g_allocations.load(), 0);
}

}  // namespace
}  // namespace i2a::can
