add_test(NAME cli.inspect_and_synth COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/inspect_cli_test.sh $<TARGET_FILE:i2a>)
add_test(NAME cli.register COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/register_cli_test.sh $<TARGET_FILE:i2a>)
