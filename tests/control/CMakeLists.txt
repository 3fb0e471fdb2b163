i2a_add_gtest(control_loop_test
  SOURCES control_loop_test.cpp
  LIBS i2a_control i2a_target_sim)
