cmake_minimum_required(VERSION 3.25)
project(i2a_rt VERSION 0.1.0 LANGUAGES C CXX)

# i2a-rt: deterministic C++ runtime for Imagine2Act / 3D Diffuser Actor policies.
# Build types: Release (default), Debug, and Sanitize (ASan + UBSan, -O1 -g).
# TSan is a separate option because it cannot be combined with ASan.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Release, Debug or Sanitize" FORCE)
endif()

option(I2A_WERROR "Treat warnings as errors (CI turns this on)" OFF)
option(I2A_TSAN "Build with ThreadSanitizer" OFF)
option(I2A_FUZZ "Build libFuzzer targets (needs clang)" OFF)
option(I2A_BUILD_TESTS "Build the tests" ON)
option(I2A_BUILD_BENCH "Build the benchmarks" ON)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(i2a_options)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(PkgConfig REQUIRED)
pkg_check_modules(XXHASH REQUIRED IMPORTED_TARGET libxxhash)
pkg_check_modules(CRYPTO REQUIRED IMPORTED_TARGET libcrypto)
find_package(Threads REQUIRED)

add_subdirectory(common)
add_subdirectory(model_format)
add_subdirectory(kernels)
add_subdirectory(runtime)
add_subdirectory(goal)
# Robot-side parts, each a folder of its own; added once it has a CMakeLists.
foreach(part robot motion safety control world)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
add_subdirectory(targets)
# The demo (issue 11): the task end to end on the simulated Franka.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/demo/CMakeLists.txt)
  add_subdirectory(demo)
endif()
add_subdirectory(tools/i2a)

if(I2A_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(I2A_BUILD_BENCH)
  add_subdirectory(bench)
endif()
