# Python tests of the exporter, the PyTorch reference and the tiny fixture,
# run with the system interpreter that has torch (/usr/bin/python3), one
# ctest test per module. They need no C++ build, except that the export
# tests also ask the built `i2a inspect` (I2A_BUILD_DIR/bin/i2a) when it is
# there. Labelled no_sanitize: the sanitizer pass would only run them twice.
set(I2A_PYTHON /usr/bin/python3)
set(I2A_PY_ENV "${I2A_TEST_ENV};PYTHONPATH=${PROJECT_SOURCE_DIR}/exporter:${CMAKE_CURRENT_SOURCE_DIR};PYTHONDONTWRITEBYTECODE=1")

foreach(module
    test_reference_units
    test_reference_official
    test_tiny_fixture
    test_export_official
    test_export_tiny
    test_export_errors
    test_export_bounds
    test_export_instructions
    test_export_verify
    test_training_losses
    test_training_model
    test_training_canonical
    test_training_export
    test_training_diagnose
    test_training_vector_token
    test_training_goal_anchor)
  add_test(NAME python.${module}
           COMMAND ${I2A_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/run_unittest.py ${module}
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(python.${module} PROPERTIES
    ENVIRONMENT "${I2A_PY_ENV}" LABELS "python;no_sanitize" SKIP_RETURN_CODE 77 TIMEOUT 900)
endforeach()

# Policy files of the tiny fixtures for other tests (e.g. the runtime's golden
# tests): ${PROJECT_BINARY_DIR}/fixtures/tiny/{tiny,ncam1,diffuser_actor,vector_token,goal_anchor}.i2a.
# A test that needs them declares FIXTURES_REQUIRED i2a_tiny_policies.
set(I2A_TINY_POLICY_DIR ${PROJECT_BINARY_DIR}/fixtures/tiny)
file(MAKE_DIRECTORY ${I2A_TINY_POLICY_DIR})
foreach(variant tiny ncam1 diffuser_actor vector_token goal_anchor)
  if(variant STREQUAL "tiny")
    set(src ${PROJECT_SOURCE_DIR}/fixtures/tiny)
  else()
    set(src ${PROJECT_SOURCE_DIR}/fixtures/tiny/${variant})
  endif()
  add_test(NAME python.export_fixture.${variant}
           COMMAND ${I2A_PYTHON} ${PROJECT_SOURCE_DIR}/exporter/tools/export_fixture.py
                   ${src} -o ${I2A_TINY_POLICY_DIR}/${variant}.i2a -q)
  set_tests_properties(python.export_fixture.${variant} PROPERTIES
    ENVIRONMENT "${I2A_PY_ENV}" LABELS "python" FIXTURES_SETUP i2a_tiny_policies TIMEOUT 300)
endforeach()
