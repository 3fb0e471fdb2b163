# Tests of the simulated tabletop world (world/).
i2a_add_gtest(world_expert_test
  SOURCES expert_test.cpp
  LIBS i2a_world)
i2a_add_gtest(world_goal_test
  SOURCES imagined_goal_test.cpp
  LIBS i2a_world)
i2a_add_gtest(world_rules_test
  SOURCES world_rules_test.cpp
  LIBS i2a_world)
i2a_add_gtest(world_render_test
  SOURCES renderer_test.cpp
  LIBS i2a_world)
i2a_add_gtest(world_zero_allocation_test
  SOURCES zero_allocation_test.cpp
  LIBS i2a_world)
i2a_add_gtest(world_demonstrations_test
  SOURCES demonstrations_test.cpp
  LIBS i2a_world)
i2a_add_gtest(world_compliant_grasp_test
  SOURCES compliant_grasp_test.cpp
  LIBS i2a_world)
