// The scripted expert, executed in the world by straight interpolation
// between its keyposes with the known T_obj, succeeds on every scene of a
// seeded set (all three families), with no contact recorded.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>

#include "robot/franka_model.h"
#include "world/expert.h"

namespace i2a::world {
namespace {

TEST(Expert, SucceedsOnEverySeededScene) {
  constexpr uint64_t kSeed = 11;
  constexpr int kScenes = 60;
  std::array<int, 3> per_family{};
  for (int i = 0; i < kScenes; ++i) {
    Result<Scene> scene = generate_scene(kSeed, static_cast<uint64_t>(i));
    ASSERT_TRUE(scene.is_ok()) << scene.status().message();
    const Scene& s = scene.value();
    ++per_family[static_cast<int>(s.task.family)];
    Result<ExpertPlan> plan = plan_expert(s, known_t_obj(s));
    ASSERT_TRUE(plan.is_ok()) << plan.status().message();
    Result<WorldSim> world = WorldSim::create(s, robot::kReadyPose, robot::kMaxGripperOpening);
    ASSERT_TRUE(world.is_ok()) << world.status().message();
    const ExecutionResult r = execute_plan(&world.value(), plan.value(), ExpertOptions{}, ExecutionOptions{}, nullptr);
    EXPECT_TRUE(r.completed) << "seed " << kSeed << " scene " << i << ": " << r.error;
    EXPECT_EQ(r.failure.kind, FailureKind::kNone) << "seed " << kSeed << " scene " << i << " (" << family_name(s.task.family) << "): " << describe(r.failure);
    EXPECT_TRUE(r.success) << "seed " << kSeed << " scene " << i << " (" << family_name(s.task.family) << "): error " << r.final_error.position * 1000
                           << " mm, " << r.final_error.angle * 180 / 3.14159265 << " deg, held " << world.value().held();
    EXPECT_EQ(r.frame_states.size(), static_cast<size_t>(kKeyposeCount));
  }
  for (int f = 0; f < 3; ++f) EXPECT_GT(per_family[f], 0) << "family " << family_name(static_cast<TaskFamily>(f)) << " never drawn";
}

}  // namespace
}  // namespace i2a::world
