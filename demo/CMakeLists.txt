# i2a_demo: the task end to end on the simulated Franka (episode runner,
# policies, the flight recorder and its replay, the report). See docs/demo.md.
add_library(i2a_demo STATIC
  flight_log.cpp
  tick_capture.cpp
  policy.cpp
  episode.cpp
  replay.cpp
  report.cpp
)
target_include_directories(i2a_demo PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(i2a_demo PUBLIC i2a_build_id i2a_world i2a_runtime i2a_control i2a_control_safety i2a_safety i2a_target_sim
  i2a_common PkgConfig::XXHASH opencv_core opencv_imgproc opencv_imgcodecs PRIVATE i2a_warnings)
