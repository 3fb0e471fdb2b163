# benchmarks by topic; each folder that exists is added
find_package(benchmark REQUIRED)
foreach(topic model_format runtime kernels goal safety control world targets)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${topic}/CMakeLists.txt)
    add_subdirectory(${topic})
  endif()
endforeach()
