add_library(i2a_common STATIC npy.cpp)
target_include_directories(i2a_common PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(i2a_common PRIVATE i2a_warnings)
