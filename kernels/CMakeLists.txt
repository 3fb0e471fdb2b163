# i2a_kernels: compute kernels by family (kernels/<family>/), one file per
# variant, and the function table filled once at start-up (dispatch.h).
# Per-ISA files get their own flags here, never the whole build (no
# -march=native): the dispatch table picks what the CPU supports at run time.
add_library(i2a_kernels STATIC
  dispatch.cpp
  gemm/gemm_scalar.cpp
  gemm/gemm_fma_k256_scalar.cpp
  gemm/packed_pack.cpp
  gemm/packed_gemm_scalar.cpp
  gemm/packed_gemm_bf16_scalar.cpp
  peak/fma_peak_scalar.cpp
  conv2d/conv2d_scalar.cpp
  conv2d/conv_pack.cpp
  norm/layernorm_scalar.cpp
  attention/softmax_scalar.cpp
  attention/softmax_exp_scalar.cpp
  attention/fused_attention_scalar.cpp
  attention/rotary_scalar.cpp
  resize/bilinear_scalar.cpp)
target_include_directories(i2a_kernels PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(i2a_kernels PUBLIC i2a_common PRIVATE i2a_warnings)

if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  # The FMA-chain GEMM's fast build: same source, std::fma as an instruction.
  target_sources(i2a_kernels PRIVATE gemm/gemm_fma_k256_fma3.cpp gemm/packed_gemm_avx2.cpp
                                     gemm/packed_gemm_avx512.cpp peak/fma_peak_avx2.cpp peak/fma_peak_avx512.cpp
                                     attention/softmax_avx2.cpp attention/softmax_avx512.cpp
                                     attention/fused_attention_avx2.cpp attention/fused_attention_avx512.cpp
                                     gemm/packed_gemm_bf16_avx512bf16.cpp gemm/packed_gemm_bf16_amx.cpp)
  set_source_files_properties(gemm/gemm_fma_k256_fma3.cpp PROPERTIES COMPILE_OPTIONS "-mfma")
  set_source_files_properties(gemm/packed_gemm_avx2.cpp peak/fma_peak_avx2.cpp attention/softmax_avx2.cpp attention/fused_attention_avx2.cpp
                              PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma")
  set_source_files_properties(gemm/packed_gemm_avx512.cpp peak/fma_peak_avx512.cpp attention/softmax_avx512.cpp
                              attention/fused_attention_avx512.cpp PROPERTIES COMPILE_OPTIONS
                              "-mavx512f;-mavx2;-mfma")
  # The opt-in bf16 kernel: installed only where CPUID reports avx512_bf16.
  set_source_files_properties(gemm/packed_gemm_bf16_avx512bf16.cpp PROPERTIES COMPILE_OPTIONS
                              "-mavx512f;-mavx512bf16")
  set_source_files_properties(gemm/packed_gemm_bf16_amx.cpp PROPERTIES COMPILE_OPTIONS
                              "-mamx-tile;-mamx-bf16;-mavx512f;-mavx512bf16")
  target_compile_definitions(i2a_kernels PRIVATE I2A_HAVE_FMA3_KERNELS=1 I2A_HAVE_X86_KERNELS=1)
elseif(CMAKE_SYSTEM_PROCESSOR MATCHES "aarch64|arm64")
  # AdvSIMD is in the aarch64 base ISA: no flag needed.
  target_sources(i2a_kernels PRIVATE gemm/packed_gemm_neon.cpp peak/fma_peak_neon.cpp attention/softmax_neon.cpp
                                     attention/fused_attention_neon.cpp)
  target_compile_definitions(i2a_kernels PRIVATE I2A_HAVE_NEON_KERNELS=1)
endif()
