# Target tests, one folder per target (added once it has a CMakeLists).
foreach(target_dir common sim franka can)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${target_dir}/CMakeLists.txt)
    add_subdirectory(${target_dir})
  endif()
endforeach()
