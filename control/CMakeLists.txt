# i2a_control: the 1 kHz loop (tick handler, chunk handoff, watchdog, tick
# log), its clock and real-time set-up, and the inference-side planner.
# See docs/control.md.
add_library(i2a_control STATIC
  control_loop.cpp
  chunk_planner.cpp
  tick_log.cpp
  monotonic_pacer.cpp
  realtime_setup.cpp
  joint_move.cpp)
target_include_directories(i2a_control PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(i2a_control PUBLIC i2a_motion i2a_robot i2a_target_common i2a_common Threads::Threads PRIVATE i2a_warnings)

# The collision check (safety/) as the planner's PathVerifier; its own
# library so the loop does not link FCL and octomap.
add_library(i2a_control_safety STATIC safety_path_verifier.cpp)
target_include_directories(i2a_control_safety PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(i2a_control_safety PUBLIC i2a_control i2a_safety PRIVATE i2a_warnings)
