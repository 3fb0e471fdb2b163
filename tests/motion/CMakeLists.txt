i2a_add_gtest(motion_test
  SOURCES joint_path_test.cpp jerk_limited_profile_test.cpp path_trajectory_test.cpp joint_limits_test.cpp
  LIBS i2a_motion i2a_robot)
