# i2a_world: the simulated tabletop world (scenes, front-camera rendering,
# imagined goals, grasp rules, the scripted expert, demonstrations on disk)
# and the i2a-world tool. See docs/world.md.
add_library(i2a_world STATIC
  shapes.cpp
  scene.cpp
  instructions.cpp
  scene_generator.cpp
  front_camera.cpp
  renderer.cpp
  world_sim.cpp
  compliant_grasp.cpp
  inverse_kinematics.cpp
  expert.cpp
  imagined_goal.cpp
  demonstrations.cpp
  policy_observation.cpp
)
target_include_directories(i2a_world PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(i2a_world PUBLIC i2a_common i2a_goal i2a_robot Eigen3::Eigen opencv_core opencv_imgcodecs PRIVATE i2a_warnings)

add_executable(i2a-world i2a_world_main.cpp)
target_link_libraries(i2a-world PRIVATE i2a_world i2a_warnings)
set_target_properties(i2a-world PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
