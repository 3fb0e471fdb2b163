# i2a_safety: the collision check of action chunks (IK, scene octree, FCL
# queries, densified JointPath, verdict). See docs/safety.md.
# Debian 12: libfcl-dev (FCL 0.7, built with octomap), libccd-dev, liboctomap-dev.
find_package(fcl 0.7 REQUIRED)
find_package(octomap REQUIRED)

add_library(i2a_safety STATIC
  inverse_kinematics.cpp
  arm_bodies.cpp
  verdict.cpp
  robot_geometry.cpp
  scene.cpp
  chunk_check.cpp
  chunk_io.cpp
)
target_include_directories(i2a_safety PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(i2a_safety
  PUBLIC i2a_robot i2a_motion i2a_common fcl octomap Eigen3::Eigen
  PRIVATE i2a_warnings)
