# Collision-check benchmark: a 25-pose chunk against a 5 mm octree of a real
# RLBench scene cloud, and the octree build from 65k points, both as ratios
# against a brute-force point-versus-capsule check of the same states.
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
add_executable(bench_safety bench_safety.cpp)
target_link_libraries(bench_safety PRIVATE i2a_safety opencv_core opencv_imgcodecs i2a_warnings)
target_include_directories(bench_safety PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(bench_safety PRIVATE
  I2A_TEST_SHARED_DIR="${I2A_SHARED_DIR}" I2A_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  I2A_TEST_BUILD_DIR="${PROJECT_BINARY_DIR}")
