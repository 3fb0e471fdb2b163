# The `i2a` command-line tool. One source file per sub-command.
add_executable(i2a
  main.cpp
  inspect_command.cpp
  synth_command.cpp
  infer_command.cpp)
target_include_directories(i2a PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(i2a PRIVATE i2a_runtime i2a_model_format i2a_common i2a_build_id i2a_warnings)
set_target_properties(i2a PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

# Imagined-goal stage commands (goal/).
target_sources(i2a PRIVATE goal_command.cpp register_command.cpp)
target_link_libraries(i2a PRIVATE i2a_goal)

# Collision check of action chunks (safety/): i2a check.
target_sources(i2a PRIVATE check_command.cpp cli_inputs.cpp)
target_link_libraries(i2a PRIVATE i2a_safety)
# i2a check --arm-config: a CAN arm's chain and spheres (targets/can/can_arm_model.h).
target_link_libraries(i2a PRIVATE i2a_target_can)

# 1 kHz loop profiling (control/, targets/): i2a rt-bench.
target_sources(i2a PRIVATE rt_bench_command.cpp)
target_link_libraries(i2a PRIVATE i2a_control i2a_target_sim)

# One joint motion through the loop on a target (sim, a CAN motor arm, or
# libfranka where built with -DI2A_WITH_LIBFRANKA=ON): i2a move.
target_sources(i2a PRIVATE move_command.cpp)
target_link_libraries(i2a PRIVATE i2a_control_safety i2a_target_can)
if(TARGET i2a_target_franka)
  target_link_libraries(i2a PRIVATE i2a_target_franka)
  target_compile_definitions(i2a PRIVATE I2A_WITH_LIBFRANKA)
endif()

# Inference benchmark per stage (runtime/, kernels/): i2a bench.
target_sources(i2a PRIVATE bench_command.cpp)

# The demo on the simulated Franka and its flight-recorder replay (demo/): i2a demo, i2a replay.
target_sources(i2a PRIVATE demo_command.cpp replay_command.cpp)
target_link_libraries(i2a PRIVATE i2a_demo)
