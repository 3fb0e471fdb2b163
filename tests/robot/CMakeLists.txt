# Tests of the Franka model (robot/): forward kinematics against an
# independent URDF-style chain, the Jacobian against finite differences,
# limits, collision volumes and the densification lever-arm bound.
i2a_add_gtest(robot_kinematics_test
  SOURCES franka_kinematics_test.cpp franka_collision_model_test.cpp
  LIBS i2a_robot i2a_common)
