i2a_add_gtest(motion_test
  SOURCES joint_path_test.cpp
  LIBS i2a_motion)
