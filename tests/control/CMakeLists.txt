i2a_add_gtest(control_loop_test
  SOURCES control_loop_test.cpp
  LIBS i2a_control i2a_target_sim)
# Replaces malloc / operator new and interposes pthread_mutex_lock for the
# whole binary, so it gets one of its own.
i2a_add_gtest(control_realtime_tick_test
  SOURCES realtime_tick_test.cpp
  LIBS i2a_control i2a_target_sim ${CMAKE_DL_LIBS})
# Threads: also built and run under TSan by tools/run-tests.sh (-R Handoff).
i2a_add_gtest(control_handoff_test
  SOURCES handoff_test.cpp
  LIBS i2a_control i2a_target_sim)
# Runs the i2a binary (a 1 s smoke run of the benchmark, not a measurement).
i2a_add_gtest(control_rt_bench_cli_test
  SOURCES rt_bench_cli_test.cpp
  LIBS)
add_dependencies(control_rt_bench_cli_test i2a)
# The planner with the real collision check (control/safety_path_verifier.h).
i2a_add_gtest(control_verified_chunk_test
  SOURCES verified_chunk_test.cpp
  LIBS i2a_control_safety i2a_target_sim)
# run_joint_move (i2a move's motion) on the simulator in real time (~3 s).
i2a_add_gtest(control_joint_move_test
  SOURCES joint_move_test.cpp
  LIBS i2a_control_safety i2a_target_sim)
i2a_add_gtest(control_latency_histogram_test
  SOURCES latency_histogram_test.cpp
  LIBS)
# Commands the robot drops as late (the state's q_d says what it holds).
i2a_add_gtest(control_dropped_command_test
  SOURCES dropped_command_test.cpp
  LIBS i2a_control i2a_target_sim)
