# i2a_model_format: the frozen policy file (SPEC.md): reader, writer, layout.
add_library(i2a_model_format STATIC
  policy_config.cpp
  policy_metadata.cpp
  policy_layout.cpp
  policy_file.cpp
  policy_writer.cpp
  noise_schedule.cpp
  synthetic_policy.cpp
  sha256.cpp)
target_include_directories(i2a_model_format PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(i2a_model_format PUBLIC i2a_common PRIVATE PkgConfig::XXHASH PkgConfig::CRYPTO i2a_warnings)
