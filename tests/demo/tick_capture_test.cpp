// The tick capture (demo/tick_capture.h) runs on the real-time thread: the
// loop's tick, the world's step and the tick buffer allocate nothing.
// Measured with a counting allocator over 9000 ticks of a keypose chunk
// with a gripper action, snapshots requested on the way.
#include <gtest/gtest.h>

#include <memory>

#include "control/chunk_planner.h"
#include "demo/tick_capture.h"
#include "robot/franka_model.h"
#include "targets/sim/sim_target.h"
#include "tests/common/counting_allocator.h"
#include "world/expert.h"

namespace i2a::demo {
namespace {

// Plays the inference side between ticks (single thread).
class Script final : public targets::TickPacer {
 public:
  std::function<void(int64_t)> between;
  int64_t ticks = 0, limit = 0;
  int wait_next_tick() noexcept override {
    if (between) between(ticks);
    ++ticks;
    return ticks > limit ? 1 << 20 : 1;
  }
};

TEST(TickCapture, TheRealTimeSideAllocatesNothing) {
  if (!I2A_COUNTING_ALLOCATOR) GTEST_SKIP() << "the sanitizer owns malloc; allocation counting runs in the Release build";
  Result<world::Scene> scene = world::generate_scene(1000, 0);
  ASSERT_TRUE(scene.is_ok());
  Result<world::WorldSim> w = world::WorldSim::create(scene.value(), robot::kReadyPose, robot::kMaxGripperOpening);
  ASSERT_TRUE(w.is_ok());
  Result<world::ExpertPlan> plan = world::plan_expert(scene.value(), world::known_t_obj(scene.value()));
  ASSERT_TRUE(plan.is_ok());
  auto loop = std::make_unique<control::ControlLoop>(control::LoopConfig{});
  auto capture = std::make_unique<TickCapture>(*loop, &w.value(), robot::kMaxGripperOpening, 12000);
  control::ChunkPlanner planner(*loop, control::PlannerConfig{});
  Script script;
  script.limit = 10000;
  WorldSnapshot snap;
  int snapshots = 0;
  script.between = [&](int64_t t) {
    if (t == 5) {
      // Submitted between ticks as the inference thread would (the planner
      // allocates: not counted, it is not the real-time side).
      g_counting.store(false);
      control::SubmitResult result;
      targets::GripperCommand close;
      close.kind = targets::GripperCommand::Kind::kGrasp;
      const std::pair<int, targets::GripperCommand> actions[] = {{0, close}};
      const robot::JointVector target = plan.value().joints[0];
      ASSERT_TRUE(planner.submit(std::span<const robot::JointVector>(&target, 1), 0, robot::kReadyPose, &result, actions).is_ok());
      g_counting.store(true);
    }
    capture->heartbeat();  // the inference side is alive (else the watchdog brakes)
    if (t % 100 == 0) capture->request_snapshot();
    if (capture->take_snapshot(&snap)) ++snapshots;
    if (t == 9000) capture->request_finish();
  };
  targets::SimConfig config;
  config.pacer = &script;
  config.max_missed_ticks = 1 << 30;
  targets::SimTarget sim(config);
  g_allocations.store(0);
  g_counting.store(true);
  sim.run(*capture);
  g_counting.store(false);
  EXPECT_EQ(g_allocations.load(), 0) << "allocations on the real-time side over " << capture->ticks().size() << " ticks";
  EXPECT_GE(capture->ticks().size(), 9000u);
  EXPECT_GT(snapshots, 20);
  EXPECT_EQ(loop->counters().chunks_switched.load(), 1) << "stale " << loop->counters().chunks_stale.load() << " mismatched " << loop->counters().chunks_mismatched.load();
  EXPECT_EQ(loop->counters().gripper_actions.load(), 1);
  EXPECT_EQ(capture->ticks().back().gripper_target, 0.0f) << "last tick " << capture->ticks().back().tick << " chunk " << capture->ticks().back().chunk_id << " mode " << int(capture->ticks().back().mode) << " q1 " << capture->ticks().back().q_c[0] << " target " << plan.value().joints[0][0];  // the grasp command reached the world
}

}  // namespace
}  // namespace i2a::demo
