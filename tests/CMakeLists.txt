# Tests sit by topic, one folder each; every folder that exists is added.
# GoogleTest comes from Debian's libgtest-dev / libgmock-dev.
find_package(GTest REQUIRED)
include(GoogleTest)

# Directory of the shared golden data, passed to tests as I2A_SHARED_DIR.
# Tests that need it skip with a clear message when it does not exist.
# (A list-valued ENVIRONMENT cannot pass through gtest_discover_tests, so
# gtest binaries get the three directories compiled in, see test_paths.h,
# and only I2A_SHARED_DIR through the environment.)
set(I2A_TEST_ENV "I2A_SHARED_DIR=${I2A_SHARED_DIR};I2A_SOURCE_DIR=${PROJECT_SOURCE_DIR};I2A_BUILD_DIR=${PROJECT_BINARY_DIR}")

# i2a_add_gtest(NAME SOURCES... LIBS lib...) : one gtest binary, its cases
# registered with ctest individually.
function(i2a_add_gtest name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main i2a_warnings)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    I2A_TEST_SHARED_DIR="${I2A_SHARED_DIR}"
    I2A_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    I2A_TEST_BUILD_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} PROPERTIES ENVIRONMENT "I2A_SHARED_DIR=${I2A_SHARED_DIR}" DISCOVERY_TIMEOUT 60)
endfunction()

foreach(topic common model_format cli exporter python runtime kernels goal robot motion safety control world targets demo fuzz)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${topic}/CMakeLists.txt)
    add_subdirectory(${topic})
  endif()
endforeach()
