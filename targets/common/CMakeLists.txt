# i2a_target_common: the RobotTarget interface every robot implements.
add_library(i2a_target_common STATIC robot_target.cpp)
target_include_directories(i2a_target_common PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(i2a_target_common PRIVATE i2a_warnings)
