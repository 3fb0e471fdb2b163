# i2a_runtime: the inference engine (policy_engine.h) and its stages.
add_library(i2a_runtime STATIC
  arena.cpp
  worker_pool.cpp
  philox_normal.cpp
  ddpm_sampler.cpp
  ddim_sampler.cpp
  engine_modes.cpp
  bf16_weights.cpp
  pose_convert.cpp
  farthest_point_sampling.cpp
  flop_count.cpp
  position_code.cpp
  model_weights.cpp
  nn_ops.cpp
  attention_layers.cpp
  backbone_stage.cpp
  encoder_stage.cpp
  head_stage.cpp
  input_validation.cpp
  input_files.cpp
  policy_engine.cpp)
target_include_directories(i2a_runtime PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(i2a_runtime PUBLIC i2a_kernels i2a_model_format i2a_common Threads::Threads
                      PRIVATE i2a_warnings)
