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
                            ${T}/dispatch_test.cpp ${T}/softmax_exp_test.cpp
                            ${T}/fused_attention_test.cpp ${T}/packed_gemm_bf16_test.cpp)
target_include_directories(kernels_test PRIVATE ${I2A_ROOT})
target_link_libraries(kernels_test PRIVATE i2a_kernels gtest gtest_main i2a_warnings)
enable_testing()
add_test(NAME kernels_test COMMAND kernels_test)

# One golden test of the whole engine on aarch64 (NEON kernels, the worker
# pool, the policy file reader): the project's tiny fixtures
# (fixtures/tiny*, exported by the host's Python, which the test runs
# through the shell), against the reference's intermediates and output.
# The policy file's checksums need libxxhash and libcrypto for arm64
# (Debian multiarch: libxxhash-dev:arm64 libssl-dev:arm64, which
# tools/install-deps.sh installs); without them only kernels_test is built.
find_package(PkgConfig REQUIRED)
set(ENV{PKG_CONFIG_LIBDIR} /usr/lib/aarch64-linux-gnu/pkgconfig:/usr/share/pkgconfig)
set(ENV{PKG_CONFIG_SYSROOT_DIR} /)
pkg_check_modules(XXHASH IMPORTED_TARGET libxxhash)
pkg_check_modules(CRYPTO IMPORTED_TARGET libcrypto)
if(NOT XXHASH_FOUND OR NOT CRYPTO_FOUND)
  message(STATUS "arm64 libxxhash / libcrypto not found: engine_golden_test not built "
                 "(install libxxhash-dev:arm64 libssl-dev:arm64)")
  return()
endif()
find_package(Threads REQUIRED)
add_subdirectory(${I2A_ROOT}/model_format model_format)
add_subdirectory(${I2A_ROOT}/runtime runtime)
add_executable(engine_golden_test ${I2A_ROOT}/tests/runtime/engine_golden_test.cpp
                                  ${I2A_ROOT}/tests/runtime/runtime_test_support.cpp)
target_include_directories(engine_golden_test PRIVATE ${I2A_ROOT})
target_compile_definitions(engine_golden_test PRIVATE
  I2A_DEFAULT_SOURCE_DIR="${I2A_ROOT}"
  I2A_DEFAULT_BUILD_DIR="${CMAKE_BINARY_DIR}"
  I2A_DEFAULT_SHARED_DIR="")
# Static: under qemu-user a dynamic binary takes its libc from the cross
# sysroot (-L) but a library only Debian's arm64 multiarch packages have
# from /lib/aarch64-linux-gnu, with that tree's libc; two glibc builds in
# one process hang in the first pthread_create (seen here with a two-line
# pthread program), which is where this test stalled before.
target_link_libraries(engine_golden_test PRIVATE i2a_runtime i2a_model_format gtest gtest_main i2a_warnings -static)
add_test(NAME engine_golden_test COMMAND engine_golden_test --gtest_filter=Fixtures/TinyFixture.*)
