# Fuzz targets: each fuzz_*.cpp defines LLVMFuzzerTestOneInput for one parser.
# With -DI2A_FUZZ=ON (clang) they link libFuzzer and are run for a bounded time
# by tools/run-fuzzers.sh; in every other build they link replay_main.cpp,
# which feeds them their seed corpus plus deterministic mutations, so each
# target is compiled and exercised by ctest (and under ASan/UBSan) everywhere.
#
# i2a_add_fuzzer(NAME SOURCE LIBS...)
function(i2a_add_fuzzer name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ${ARGN} i2a_warnings)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  set(corpus ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  if(I2A_FUZZ)
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  else()
    target_sources(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/replay_main.cpp)
    add_test(NAME ${name}.replay COMMAND ${name} ${corpus} --mutations 20000 --seed 1)
    set_tests_properties(${name}.replay PROPERTIES ENVIRONMENT "${I2A_TEST_ENV}")
  endif()
endfunction()

i2a_add_fuzzer(fuzz_npy fuzz_npy.cpp i2a_common)
i2a_add_fuzzer(fuzz_policy_inputs fuzz_policy_inputs.cpp i2a_runtime)
i2a_add_fuzzer(fuzz_policy_file fuzz_policy_file.cpp i2a_model_format PkgConfig::XXHASH)
if(TARGET i2a_model_format_test_util)
  add_executable(make_policy_corpus make_policy_corpus.cpp)
  target_link_libraries(make_policy_corpus PRIVATE i2a_model_format_test_util i2a_warnings)
endif()
i2a_add_fuzzer(fuzz_ply fuzz_ply.cpp i2a_goal)
i2a_add_fuzzer(fuzz_matrix_text fuzz_matrix_text.cpp i2a_goal)
i2a_add_fuzzer(fuzz_intrinsics fuzz_intrinsics.cpp i2a_goal)
i2a_add_fuzzer(fuzz_check_inputs fuzz_check_inputs.cpp i2a_safety)
if(TARGET i2a_demo)
  i2a_add_fuzzer(fuzz_flight_log fuzz_flight_log.cpp i2a_demo PkgConfig::XXHASH)
endif()
if(TARGET i2a_target_can)
  i2a_add_fuzzer(fuzz_can_arm_config fuzz_can_arm_config.cpp i2a_target_can)
endif()
