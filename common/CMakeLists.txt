add_library(i2a_common STATIC npy.cpp)
target_include_directories(i2a_common PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(i2a_common PRIVATE i2a_warnings)

# The build's identity (common/build_id.h): the header is written at every
# build (only when the commit changed), so it never goes stale.
set(I2A_BUILD_ID_DIR ${PROJECT_BINARY_DIR}/generated)
add_custom_target(i2a_build_id_header
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUT=${I2A_BUILD_ID_DIR}/i2a_build_id.h
          -DVERSION=${PROJECT_VERSION} -P ${PROJECT_SOURCE_DIR}/cmake/write_build_id.cmake
  BYPRODUCTS ${I2A_BUILD_ID_DIR}/i2a_build_id.h
  VERBATIM)
add_library(i2a_build_id STATIC build_id.cpp)
add_dependencies(i2a_build_id i2a_build_id_header)
target_include_directories(i2a_build_id PUBLIC ${PROJECT_SOURCE_DIR} PRIVATE ${I2A_BUILD_ID_DIR})
target_link_libraries(i2a_build_id PRIVATE i2a_warnings)
