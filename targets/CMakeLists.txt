# Robot targets, one folder each (sim: the default simulated Franka; franka:
# libfranka, built only when found; can: SocketCAN motor arms). Each is added
# once it has a CMakeLists.
foreach(target_dir common sim franka can)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${target_dir}/CMakeLists.txt)
    add_subdirectory(${target_dir})
  endif()
endforeach()
