i2a_add_gtest(target_sim_test
  SOURCES sim_target_test.cpp
  LIBS i2a_target_sim)
