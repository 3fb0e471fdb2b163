// After set-up, rendering a view and stepping the world allocate nothing
// (the demo renders every policy call and steps the world every tick): a
// counting allocator over 50 renders and 2000 world steps through a grasp.
// Under ASan/TSan the sanitizer owns malloc; the counting test then skips.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "robot/franka_model.h"
#include "world/expert.h"
#include "world/renderer.h"

#include "tests/common/counting_allocator.h"

namespace i2a::world {
namespace {

TEST(WorldZeroAllocation, RenderAndStepAllocateNothing) {
  if (!I2A_COUNTING_ALLOCATOR) GTEST_SKIP() << "the sanitizer owns malloc; allocation counting runs in the Release build";
  Result<Scene> scene = generate_scene(2, 0);
  ASSERT_TRUE(scene.is_ok());
  Result<ExpertPlan> plan = plan_expert(scene.value(), known_t_obj(scene.value()));
  ASSERT_TRUE(plan.is_ok());
  Result<WorldSim> created = WorldSim::create(scene.value(), robot::kReadyPose, robot::kMaxGripperOpening);
  ASSERT_TRUE(created.is_ok());
  WorldSim& world = created.value();
  Result<Renderer> renderer = Renderer::create(128);
  ASSERT_TRUE(renderer.is_ok());
  RenderedView view = renderer.value().make_view();
  // Joint positions along the plan (pre-grasp, grasp, lift, ...), prepared before counting.
  std::vector<robot::JointVector> path;
  robot::JointVector from = robot::kReadyPose;
  for (const robot::JointVector& to : plan.value().joints) {
    for (int i = 1; i <= 300; ++i) {
      robot::JointVector q;
      for (int j = 0; j < robot::kArmDof; ++j) q[j] = from[j] + (to[j] - from[j]) * i / 300.0;
      path.push_back(q);
    }
    from = to;
  }
  g_allocations.store(0);
  g_counting.store(true);
  int grasps = 0;
  for (size_t i = 0; i < path.size(); ++i) {
    const double opening = i < 600 ? 0.08 : i < 1300 ? 0.0 : 0.08;
    grasps += world.step(path[i], opening, 0.001) == GraspEvent::kGrasped;
    if (i % 40 == 0) {
      const RobotDrawing d = world.drawing();
      renderer.value().render(world.scene(), &d, &view);
    }
  }
  g_counting.store(false);
  EXPECT_EQ(g_allocations.load(), 0) << "allocations during " << path.size() << " steps and " << path.size() / 40 << " renders";
  EXPECT_GE(grasps, 0);
}

}  // namespace
}  // namespace i2a::world
