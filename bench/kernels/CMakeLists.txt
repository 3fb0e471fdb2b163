# Kernel benchmarks: the FMA peak of the ISA measured in the same run, every
# kernel of kernels/kernel_list.h at the policy's shapes as a share of it.
add_executable(bench_gemm_kernels bench_gemm_kernels.cpp)
target_link_libraries(bench_gemm_kernels PRIVATE i2a_kernels i2a_warnings)
target_include_directories(bench_gemm_kernels PRIVATE ${PROJECT_SOURCE_DIR})
# The fused attention of one head against the packed-GEMM path it replaced.
add_executable(bench_attention_kernels bench_attention_kernels.cpp)
target_link_libraries(bench_attention_kernels PRIVATE i2a_kernels i2a_warnings)
target_include_directories(bench_attention_kernels PRIVATE ${PROJECT_SOURCE_DIR})
