# The kernel library and kernels_test alone, for a cross build (aarch64:
# NEON variants) run under qemu-user, without the rest of the project's
# dependencies (Eigen, OpenCV, ...). GoogleTest is built from Debian's
# googletest sources (/usr/src/googletest) for the target.
#   cmake -S tests/kernels/cross -B build/aarch64 -DCMAKE_TOOLCHAIN_FILE=cmake/aarch64-linux-gnu.cmake \
#         -DCMAKE_BUILD_TYPE=Release -DI2A_WERROR=ON
#   cmake --build build/aarch64 -j2 && qemu-aarch64 -L /usr/aarch64-linux-gnu build/aarch64/kernels_test
cmake_minimum_required(VERSION 3.25)
project(i2a_kernels_cross LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()
option(I2A_WERROR "Treat warnings as errors" OFF)
option(I2A_TSAN "unused here" OFF)

get_filename_component(I2A_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../../.. ABSOLUTE)
list(APPEND CMAKE_MODULE_PATH ${I2A_ROOT}/cmake)
include(i2a_options)
# The project's CMakeLists files name include roots by PROJECT_SOURCE_DIR.
set(PROJECT_SOURCE_DIR ${I2A_ROOT})

add_subdirectory(${I2A_ROOT}/common common)
add_subdirectory(${I2A_ROOT}/kernels kernels)

set(INSTALL_GTEST OFF CACHE BOOL "" FORCE)
set(BUILD_GMOCK OFF CACHE BOOL "" FORCE)
add_subdirectory(/usr/src/googletest googletest EXCLUDE_FROM_ALL)

set(T ${I2A_ROOT}/tests/kernels)
add_executable(kernels_test ${T}/gemm_test.cpp ${T}/packed_gemm_test.cpp ${T}/vector_kernels_test.cpp
                            ${T}/conv_gemm_test.cpp ${T}/conv2d_test.cpp ${T}/elementwise_kernels_test.cpp
                            ${T}/dispatch_test.cpp ${T}/softmax_exp_test.cpp)
target_include_directories(kernels_test PRIVATE ${I2A_ROOT})
target_link_libraries(kernels_test PRIVATE i2a_kernels gtest gtest_main i2a_warnings)
enable_testing()
add_test(NAME kernels_test COMMAND kernels_test)
