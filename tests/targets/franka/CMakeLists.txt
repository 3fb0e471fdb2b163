# The libfranka backend against a simulated FCI server: libfranka's own
# MockServer (test/mock_server.cpp, test/helpers.cpp of the libfranka source
# tree the backend was built from), compiled from that tree at build time,
# never copied here. Configure with -DI2A_WITH_LIBFRANKA=ON
# -DI2A_LIBFRANKA_SOURCE_DIR=<libfranka source, with its common/ submodule>.
set(I2A_LIBFRANKA_SOURCE_DIR "" CACHE PATH "libfranka source tree (for its MockServer in the backend test)")
if(I2A_WITH_LIBFRANKA AND I2A_LIBFRANKA_SOURCE_DIR)
  find_package(Franka REQUIRED)  # imported targets are directory-scoped
  find_package(Poco REQUIRED COMPONENTS Net Foundation)
  add_library(i2a_franka_mock_server STATIC
    ${I2A_LIBFRANKA_SOURCE_DIR}/test/mock_server.cpp
    ${I2A_LIBFRANKA_SOURCE_DIR}/test/helpers.cpp)
  target_include_directories(i2a_franka_mock_server SYSTEM PUBLIC
    ${I2A_LIBFRANKA_SOURCE_DIR}/test ${I2A_LIBFRANKA_SOURCE_DIR}/src ${I2A_LIBFRANKA_SOURCE_DIR}/common/include)
  target_compile_options(i2a_franka_mock_server PRIVATE -w)
  target_link_libraries(i2a_franka_mock_server PUBLIC Franka::Franka Poco::Net Poco::Foundation GTest::gtest Eigen3::Eigen)
  i2a_add_gtest(target_franka_test
    SOURCES franka_target_test.cpp
    LIBS i2a_target_franka i2a_franka_mock_server)
endif()

# The whole loop over libfranka (run_joint_move: planner + loop + this
# target) against a simulated FCI that streams states at 1 kHz and records
# the commands (fci_robot_server.h, the protocol types of the same libfranka
# tree). The model follows the libfranka version: Panda for 0.9.x, FR3 from
# 0.10 on. These and target_franka_test share the FCI port 1337: run them
# one at a time (ctest -j1, or the binaries).
if(I2A_WITH_LIBFRANKA AND I2A_LIBFRANKA_SOURCE_DIR)
  add_library(i2a_fci_robot_server STATIC fci_robot_server.cpp)
  target_include_directories(i2a_fci_robot_server PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR})
  target_include_directories(i2a_fci_robot_server SYSTEM PUBLIC ${I2A_LIBFRANKA_SOURCE_DIR}/common/include)
  target_link_libraries(i2a_fci_robot_server PUBLIC i2a_motion i2a_robot i2a_common PRIVATE i2a_warnings)
  if(Franka_VERSION VERSION_GREATER_EQUAL 0.10)
    set(i2a_libfranka_fr3 1)
    set(i2a_libfranka_model fr3)
  else()
    set(i2a_libfranka_fr3 0)
    set(i2a_libfranka_model panda)
  endif()
  i2a_add_gtest(target_franka_joint_move_test
    SOURCES franka_joint_move_test.cpp
    LIBS i2a_fci_robot_server i2a_target_franka i2a_control_safety Franka::Franka)
  target_compile_definitions(target_franka_joint_move_test PRIVATE I2A_LIBFRANKA_FR3=${i2a_libfranka_fr3})
  target_include_directories(target_franka_joint_move_test SYSTEM PRIVATE ${I2A_LIBFRANKA_SOURCE_DIR}/common/include)

  # A server process for `i2a move --target franka --robot-ip 127.0.0.1`.
  add_executable(fci_robot_server fci_robot_server_main.cpp)
  target_link_libraries(fci_robot_server PRIVATE i2a_fci_robot_server i2a_warnings)
  if(TARGET i2a)
    add_test(NAME target_franka.move_cli
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/franka_move_cli_test.sh $<TARGET_FILE:i2a> $<TARGET_FILE:fci_robot_server> ${i2a_libfranka_model})
    set_tests_properties(target_franka.move_cli PROPERTIES RESOURCE_LOCK franka_fci_port TIMEOUT 120)
  endif()
endif()
