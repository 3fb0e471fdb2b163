# i2a_target_can: SocketCAN motor arms (MIT-mode DaMiao / CubeMars motors).
# See docs/can.md. libsocketcan (Debian's libsocketcan-dev) reads controller
# state and bitrate; it is linked statically so the VM test binaries stay static.
find_library(I2A_SOCKETCAN_LIBRARY NAMES libsocketcan.a socketcan REQUIRED)

add_library(i2a_target_can STATIC
  can_filters.cpp
  fd_can_transport.cpp
  socketcan_transport.cpp
  socketpair_transport.cpp
  interface_state.cpp
  motor_models.cpp
  mit_protocol.cpp
  arm_config.cpp
  bus_fault.cpp
  can_arm.cpp
  simulated_motors.cpp
  can_arm_kinematics.cpp
  can_arm_model.cpp
  can_robot_target.cpp
  arm_bus.cpp
  can_bus_target.cpp
)
target_include_directories(i2a_target_can PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(i2a_target_can
  PUBLIC i2a_common i2a_target_common i2a_robot Eigen3::Eigen ${I2A_SOCKETCAN_LIBRARY}
  PRIVATE i2a_warnings)

# The simulated motors as a process on a real (v)can interface.
add_executable(i2a-can-sim-motors sim_motors_main.cpp)
target_link_libraries(i2a-can-sim-motors PRIVATE i2a_target_can i2a_warnings)
