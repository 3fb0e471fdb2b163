i2a_add_gtest(kernels_test
  SOURCES gemm_test.cpp packed_gemm_test.cpp vector_kernels_test.cpp conv_gemm_test.cpp conv2d_test.cpp elementwise_kernels_test.cpp dispatch_test.cpp
          softmax_exp_test.cpp fused_attention_test.cpp packed_gemm_bf16_test.cpp
  LIBS i2a_kernels)
