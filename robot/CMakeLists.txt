# i2a_robot: the arm description every target provides (arm_model.h) and
# its kinematics (arm_kinematics.h); the Franka Panda / FR3 model (DH kinematics, Jacobian, joint
# limits, coarse collision capsules). Used by the collision check (safety/)
# and the simulator (targets/sim). See docs/safety.md.
add_library(i2a_robot STATIC
  arm_model.cpp
  arm_kinematics.cpp
  franka_model.cpp
  franka_kinematics.cpp
  franka_collision_model.cpp
)
target_include_directories(i2a_robot PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(i2a_robot PUBLIC Eigen3::Eigen PRIVATE i2a_warnings)
