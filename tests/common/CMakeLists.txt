i2a_add_gtest(common_tests SOURCES npy_test.cpp LIBS i2a_common)
