# Tests of the arm models (robot/): the arm description (Panda / FR3
# instances, serial chains against the DH model and finite differences);
# the Franka model: forward kinematics against an
# independent URDF-style chain, the Jacobian against finite differences,
# limits, collision volumes and the densification lever-arm bound.
i2a_add_gtest(robot_kinematics_test
  SOURCES franka_kinematics_test.cpp franka_collision_model_test.cpp arm_model_test.cpp
  LIBS i2a_robot i2a_common)
