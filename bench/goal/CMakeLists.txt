# Goal-stage benchmarks: goal assembly at 1024x1024 and registration of 50k
# points, each with a baseline measured in the same run.
add_executable(bench_goal bench_goal.cpp)
target_link_libraries(bench_goal PRIVATE i2a_goal benchmark::benchmark i2a_warnings)
target_include_directories(bench_goal PRIVATE ${PROJECT_SOURCE_DIR})
