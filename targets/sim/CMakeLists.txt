# i2a_target_sim: the simulated Franka (the default target). See docs/control.md.
add_library(i2a_target_sim STATIC sim_target.cpp)
target_include_directories(i2a_target_sim PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(i2a_target_sim PUBLIC i2a_target_common i2a_motion i2a_robot PRIVATE i2a_warnings)
