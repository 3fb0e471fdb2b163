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
