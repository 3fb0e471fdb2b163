# Tests of the demo (demo/): the whole pipeline on the scripted expert's
# keyposes (the oracle), replay identity and a tampered log, the flight
# log's parser errors, the tick capture's zero allocations, i2a demo end to end.
i2a_add_gtest(demo_pipeline_test
  SOURCES pipeline_test.cpp
  LIBS i2a_demo)
i2a_add_gtest(demo_flight_log_test
  SOURCES flight_log_test.cpp
  LIBS i2a_demo)
i2a_add_gtest(demo_report_test
  SOURCES report_test.cpp
  LIBS i2a_demo)
i2a_add_gtest(demo_tick_capture_test
  SOURCES tick_capture_test.cpp
  LIBS i2a_demo)
add_test(NAME demo.cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/demo_cli_test.sh $<TARGET_FILE:i2a> ${PROJECT_SOURCE_DIR})
set_tests_properties(demo.cli PROPERTIES TIMEOUT 600)
