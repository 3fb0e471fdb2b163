add_test(NAME cli.inspect_and_synth COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/inspect_cli_test.sh $<TARGET_FILE:i2a>)
add_test(NAME cli.register COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/register_cli_test.sh $<TARGET_FILE:i2a>)
# i2a move on the simulator (real-time paced, ~15 s); make_check_inputs
# (tests/safety) writes its scene and joint goals.
add_test(NAME cli.move COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/move_cli_test.sh $<TARGET_FILE:i2a>
                               $<TARGET_FILE:make_check_inputs>)
