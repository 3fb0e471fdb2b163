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
