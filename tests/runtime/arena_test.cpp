// The arena planner: live buffers never overlap, dead ones are reused, every
// offset is 64-byte aligned, the plan is deterministic; the arena is aligned.
#include <gtest/gtest.h>

#include <random>

#include "runtime/arena.h"

namespace i2a::runtime {
namespace {

TEST(ArenaPlanner, DisjointLifetimesShareBytesLiveOnesNever) {
  ArenaPlanner p;
  const BufferId a = p.request("a", 1000, 0, 0);
  const BufferId b = p.request("b", 1000, 1, 1);
  const BufferId c = p.request("c", 10, 0, 1);
  const size_t total = p.plan();
  EXPECT_TRUE(p.check_no_live_overlap().is_ok());
  EXPECT_EQ(p.offset(a), p.offset(b)) << "a and b are never live together";
  EXPECT_NE(p.offset(a), p.offset(c));
  EXPECT_EQ(total, align_up(1000) + align_up(10));
}

TEST(ArenaPlanner, RandomPlansAreValidAlignedAndDeterministic) {
  for (uint32_t seed = 1; seed <= 50; ++seed) {
    SCOPED_TRACE(seed);
    std::mt19937 rng(seed);
    ArenaPlanner p1, p2;
    for (int i = 0; i < 40; ++i) {
      const size_t bytes = 1 + rng() % 5000;
      const int first = static_cast<int>(rng() % 6);
      const int last = first + static_cast<int>(rng() % 3);
      p1.request("buf" + std::to_string(i), bytes, first, last);
      p2.request("buf" + std::to_string(i), bytes, first, last);
    }
    const size_t t1 = p1.plan(), t2 = p2.plan();
    ASSERT_TRUE(p1.check_no_live_overlap().is_ok()) << p1.check_no_live_overlap().message();
    EXPECT_EQ(t1, t2);
    size_t sum = 0;
    for (BufferId id = 0; id < 40; ++id) {
      EXPECT_EQ(p1.offset(id), p2.offset(id));
      EXPECT_EQ(p1.offset(id) % kArenaAlignment, 0u);
      EXPECT_LE(p1.offset(id) + p1.requests()[id].bytes, t1);
      sum += p1.requests()[id].bytes;
    }
    EXPECT_LE(t1, sum);
  }
}

TEST(ArenaPlanner, OverlapCheckCatchesABrokenPlan) {
  const std::vector<BufferRequest> requests = {{"x", 256, 0, 1}, {"y", 256, 1, 2}, {"z", 256, 3, 3}};
  EXPECT_TRUE(ArenaPlanner::check_plan(requests, {0, 256, 0}).is_ok());  // z reuses x's bytes: fine
  const Status st = ArenaPlanner::check_plan(requests, {0, 128, 512});  // x and y both live in phase 1
  ASSERT_FALSE(st.is_ok());
  EXPECT_NE(st.message().find("'x' and 'y'"), std::string::npos) << st.message();
  EXPECT_FALSE(ArenaPlanner::check_plan(requests, {0, 256, 70}).is_ok());  // misaligned
}

TEST(Arena, IsAlignedAndZeroed) {
  auto a = Arena::create(1000);
  ASSERT_TRUE(a.is_ok());
  EXPECT_EQ(reinterpret_cast<uintptr_t>(a.value()->base()) % kArenaAlignment, 0u);
  EXPECT_GE(a.value()->size(), 1000u);
  for (size_t i = 0; i < a.value()->size(); ++i) ASSERT_EQ(a.value()->base()[i], 0);
}

}  // namespace
}  // namespace i2a::runtime
