# Tests of the imagined-goal stage (goal/). Tests that need the shared RLBench
# data skip with a message when I2A_SHARED_DIR does not hold it.
i2a_add_gtest(goal_io_test
  SOURCES ply_io_test.cpp matrix_text_test.cpp camera_test.cpp depth_image_test.cpp mask_image_test.cpp
  LIBS i2a_goal PkgConfig::XXHASH)
i2a_add_gtest(goal_geometry_test
  SOURCES kabsch_test.cpp kd_tree_test.cpp point_image_render_test.cpp consistency_monitor_test.cpp scene_test.cpp
  LIBS i2a_goal)
i2a_add_gtest(goal_registration_test
  SOURCES registration_test.cpp
  LIBS i2a_goal)
# The robustness matrix (issue 10): both directions, every factor.
i2a_add_gtest(goal_registration_matrix_test
  SOURCES registration_matrix_test.cpp
  LIBS i2a_goal)
# Buffer reuse across calls (replaces the global operator new to count).
i2a_add_gtest(goal_workspace_test
  SOURCES goal_workspace_test.cpp
  LIBS i2a_goal)
i2a_add_gtest(goal_stage_test
  SOURCES goal_stage_test.cpp
  LIBS i2a_goal)
# The CLI end-to-end test runs the i2a binary.
if(TARGET i2a)
  add_dependencies(goal_stage_test i2a)
endif()

# The test environment (I2A_SOURCE_DIR, I2A_BUILD_DIR) does not reach ctest
# through gtest_discover_tests' ENVIRONMENT list (only its first entry does),
# so the goal tests also get the two directories at compile time; the
# environment variables, when set, take precedence.
foreach(t goal_io_test goal_geometry_test goal_registration_test goal_registration_matrix_test goal_stage_test)
  target_compile_definitions(${t} PRIVATE I2A_GOAL_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}" I2A_GOAL_TEST_BUILD_DIR="${PROJECT_BINARY_DIR}")
endforeach()
