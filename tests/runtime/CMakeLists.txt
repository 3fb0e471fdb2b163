add_library(i2a_runtime_test_support STATIC runtime_test_support.cpp)
target_link_libraries(i2a_runtime_test_support PUBLIC i2a_runtime i2a_model_format GTest::gtest PRIVATE i2a_warnings)
target_include_directories(i2a_runtime_test_support PUBLIC ${PROJECT_SOURCE_DIR})
# Fallbacks when the environment ctest sets is missing (running a binary by hand).
target_compile_definitions(i2a_runtime_test_support PRIVATE
  I2A_DEFAULT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  I2A_DEFAULT_BUILD_DIR="${PROJECT_BINARY_DIR}"
  I2A_DEFAULT_SHARED_DIR="${I2A_SHARED_DIR}")

i2a_add_gtest(runtime_unit_test
  SOURCES arena_test.cpp worker_pool_test.cpp philox_test.cpp sampler_test.cpp pose_convert_test.cpp
          fps_test.cpp position_code_test.cpp
  LIBS i2a_runtime_test_support)
i2a_add_gtest(runtime_engine_test
  SOURCES engine_determinism_test.cpp bad_input_test.cpp ddim_test.cpp bf16_mode_test.cpp
  LIBS i2a_runtime_test_support)
i2a_add_gtest(runtime_golden_test
  SOURCES engine_golden_test.cpp
  LIBS i2a_runtime_test_support)
# The counting allocator replaces malloc / operator new for the whole binary,
# so it gets one of its own.
i2a_add_gtest(runtime_zero_allocation_test
  SOURCES zero_allocation_test.cpp
  LIBS i2a_runtime_test_support)
i2a_add_gtest(runtime_infer_cli_test
  SOURCES infer_cli_test.cpp
  LIBS i2a_runtime_test_support)
# The CLI test runs the i2a binary.
add_dependencies(runtime_infer_cli_test i2a)
