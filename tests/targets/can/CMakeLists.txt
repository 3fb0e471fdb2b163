# CAN target tests. The unit tests run over the socketpair transport on any
# kernel; can_vcan_test needs PF_CAN and vcan0 and runs inside the VM
# (tools/vm/run-can-vm-test.sh, the ctest case can_vm); on a kernel without
# CAN it skips.
i2a_add_gtest(can_protocol_test SOURCES can_protocol_test.cpp LIBS i2a_target_can)
i2a_add_gtest(can_config_test SOURCES can_config_test.cpp LIBS i2a_target_can)
i2a_add_gtest(can_socketpair_transport_test SOURCES can_socketpair_transport_test.cpp LIBS i2a_target_can)
i2a_add_gtest(can_arm_test SOURCES can_arm_test.cpp LIBS i2a_target_can Threads::Threads)
