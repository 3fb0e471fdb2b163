# Tests of the collision check (safety/): IK, scene, every verdict reason,
# the thin obstacle between two samples, held objects, placing, a real
# RLBench scene (skips when ../shared is absent), the zero-allocation check.
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
i2a_add_gtest(safety_check_test
  SOURCES inverse_kinematics_test.cpp scene_test.cpp chunk_check_test.cpp held_object_test.cpp
          chunk_io_test.cpp rlbench_scene_test.cpp
  LIBS i2a_safety opencv_core opencv_imgcodecs)

# The Panda / FR3 through robot::ArmModel against the digest recorded by the
# Franka-only check (tests/safety/golden/).
i2a_add_gtest(safety_franka_equivalence_test SOURCES franka_equivalence_test.cpp LIBS i2a_safety)

# `i2a check` end to end (exit codes, JSON, one stderr line); inputs are
# written by make_check_inputs into a temporary directory.
add_executable(make_check_inputs make_check_inputs.cpp)
target_link_libraries(make_check_inputs PRIVATE i2a_safety i2a_common i2a_warnings)
target_include_directories(make_check_inputs PRIVATE ${PROJECT_SOURCE_DIR})
if(TARGET i2a)
  add_test(NAME cli.check COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_cli_test.sh $<TARGET_FILE:i2a>
                                       $<TARGET_FILE:make_check_inputs>)
endif()

# The collision check of a CAN arm's serial chain (OpenArm's config):
# spheres, lever arms, self-collision, IK on the chain.
if(TARGET i2a_target_can)
  i2a_add_gtest(safety_chain_arm_test SOURCES chain_arm_check_test.cpp LIBS i2a_safety i2a_target_can)
endif()
if(TARGET i2a_target_can)
  # Its own binary: the counting allocator replaces malloc for the whole program.
  i2a_add_gtest(safety_chain_zero_allocation_test SOURCES chain_zero_allocation_test.cpp
    LIBS i2a_safety i2a_target_can ${CMAKE_DL_LIBS})
endif()
