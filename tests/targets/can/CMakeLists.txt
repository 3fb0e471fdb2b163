# CAN target tests. The unit tests run over the socketpair transport on any
# kernel; can_vcan_test needs PF_CAN and vcan0 and runs inside the VM
# (tools/vm/run-can-vm-test.sh, the ctest case can_vm); on a kernel without
# CAN it skips.
i2a_add_gtest(can_protocol_test SOURCES can_protocol_test.cpp LIBS i2a_target_can)
i2a_add_gtest(can_config_test SOURCES can_config_test.cpp LIBS i2a_target_can)
i2a_add_gtest(can_socketpair_transport_test SOURCES can_socketpair_transport_test.cpp LIBS i2a_target_can)
i2a_add_gtest(can_arm_test SOURCES can_arm_test.cpp LIBS i2a_target_can Threads::Threads)

# Static binaries for the test VM (no sanitizer runtime can be linked statically).
if(NOT CMAKE_BUILD_TYPE STREQUAL "Sanitize" AND NOT I2A_TSAN AND NOT I2A_FUZZ AND TARGET i2a_control)
  add_executable(can_vcan_test can_vcan_test.cpp)
  target_link_libraries(can_vcan_test PRIVATE i2a_target_can i2a_control GTest::gtest GTest::gtest_main i2a_warnings)
  target_include_directories(can_vcan_test PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_options(can_vcan_test PRIVATE -static)
  add_executable(i2a-can-sim-motors-static ${PROJECT_SOURCE_DIR}/targets/can/sim_motors_main.cpp)
  target_link_libraries(i2a-can-sim-motors-static PRIVATE i2a_target_can i2a_warnings)
  target_link_options(i2a-can-sim-motors-static PRIVATE -static)
  add_executable(can_vm_bench ${PROJECT_SOURCE_DIR}/tools/vm/can_vm_bench.cpp)
  target_link_libraries(can_vm_bench PRIVATE i2a_target_can Threads::Threads i2a_warnings)
  target_include_directories(can_vm_bench PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_options(can_vm_bench PRIVATE -static)
  add_executable(i2a-vm-vcan-setup ${PROJECT_SOURCE_DIR}/tools/vm/vcan_setup.cpp)
  target_link_libraries(i2a-vm-vcan-setup PRIVATE i2a_warnings)
  target_link_options(i2a-vm-vcan-setup PRIVATE -static)
  # The VM test: boots Debian's kernel under qemu (TCG) with these binaries.
  add_test(NAME can_vm COMMAND bash ${PROJECT_SOURCE_DIR}/tools/vm/run-can-vm-test.sh
           $<TARGET_FILE:can_vcan_test> $<TARGET_FILE:can_vm_bench> $<TARGET_FILE:i2a-can-sim-motors-static>
           $<TARGET_FILE:i2a-vm-vcan-setup>
           ${PROJECT_SOURCE_DIR}/fixtures/can/openarm_v10.conf ${PROJECT_BINARY_DIR}/can-vm)
  set_tests_properties(can_vm PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 400 LABELS "vm;slow;no_sanitize")
endif()
i2a_add_gtest(can_robot_target_test SOURCES can_robot_target_test.cpp LIBS i2a_target_can Threads::Threads)
i2a_add_gtest(can_zero_allocation_test SOURCES can_zero_allocation_test.cpp LIBS i2a_target_can Threads::Threads)
if(TARGET i2a_control)
  i2a_add_gtest(can_control_loop_test SOURCES can_control_loop_test.cpp LIBS i2a_target_can i2a_control i2a_control_safety Threads::Threads)
  i2a_add_gtest(can_missed_ticks_test SOURCES can_missed_ticks_test.cpp LIBS i2a_target_can i2a_control Threads::Threads)
endif()
