# Runtime benchmarks: small mains that report median / p99 / worst and ratios
# against a baseline measured in the same run. Not run by ctest.
add_executable(bench_inference inference_bench.cpp)
target_link_libraries(bench_inference PRIVATE i2a_runtime i2a_model_format i2a_warnings)
target_include_directories(bench_inference PRIVATE ${PROJECT_SOURCE_DIR})

add_executable(bench_kernels kernels_bench.cpp)
target_link_libraries(bench_kernels PRIVATE i2a_kernels i2a_warnings)
target_include_directories(bench_kernels PRIVATE ${PROJECT_SOURCE_DIR})
