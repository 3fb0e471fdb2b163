# i2a_motion: joint-space path geometry, jerk-limited time parameterisation,
# the Franka joint limits and rate limiting (pure, fixed-size functions).
# See docs/control.md.
add_library(i2a_motion STATIC
  joint_path.cpp
  joint_limits.cpp
  jerk_limited_profile.cpp
  path_trajectory.cpp
  rate_limit.cpp
  blend_start.cpp)
target_include_directories(i2a_motion PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(i2a_motion PUBLIC i2a_common PRIVATE i2a_warnings)
