# i2a_kernels: compute kernels by family (kernels/<family>/), one file per
# variant, and the function table filled once at start-up (dispatch.h).
# Only scalar reference kernels exist so far; per-ISA files will get their own
# flags here, never the whole build, e.g.
#   set_source_files_properties(gemm/gemm_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma")
add_library(i2a_kernels STATIC
  dispatch.cpp
  gemm/gemm_scalar.cpp
  gemm/gemm_fma_k256_scalar.cpp
  conv2d/conv2d_scalar.cpp
  norm/layernorm_scalar.cpp
  attention/softmax_scalar.cpp
  attention/rotary_scalar.cpp
  resize/bilinear_scalar.cpp)
target_include_directories(i2a_kernels PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(i2a_kernels PUBLIC i2a_common PRIVATE i2a_warnings)

# The FMA-chain GEMM's fast build: same source, std::fma as an instruction.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  target_sources(i2a_kernels PRIVATE gemm/gemm_fma_k256_fma3.cpp)
  set_source_files_properties(gemm/gemm_fma_k256_fma3.cpp PROPERTIES COMPILE_OPTIONS "-mfma")
  target_compile_definitions(i2a_kernels PRIVATE I2A_HAVE_FMA3_KERNELS=1)
endif()
