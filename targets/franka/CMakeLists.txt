# i2a_target_franka: the RobotTarget over libfranka (0.9.x for the Panda,
# 0.13.x for the FR3). libfranka is not a Debian package: build it on the
# robot PC (docs/control.md) and configure with -DI2A_WITH_LIBFRANKA=ON
# (and -DFranka_DIR=<prefix>/lib/cmake/Franka if it is not in a system path).
option(I2A_WITH_LIBFRANKA "Build the libfranka target (needs libfranka installed)" OFF)
if(I2A_WITH_LIBFRANKA)
  find_package(Franka REQUIRED)
  message(STATUS "libfranka ${Franka_VERSION}: building targets/franka")
  add_library(i2a_target_franka STATIC franka_target.cpp)
  target_include_directories(i2a_target_franka PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(i2a_target_franka PUBLIC i2a_target_common i2a_control Franka::Franka PRIVATE i2a_warnings)
endif()
