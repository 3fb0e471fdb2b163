# World benchmarks: rendering against a brute-force baseline, a world step
# against its own forward kinematics (docs/world.md).
add_executable(bench_world bench_world.cpp)
target_link_libraries(bench_world PRIVATE i2a_world benchmark::benchmark i2a_warnings)
target_include_directories(bench_world PRIVATE ${PROJECT_SOURCE_DIR})
