# i2a_goal: the imagined-goal stage (goal RGB / point image, T_obj, the
# object-action consistency monitor). See docs/goal.md.
find_path(I2A_NANOFLANN_INCLUDE nanoflann.hpp REQUIRED)

add_library(i2a_goal STATIC
  file_io.cpp
  point_cloud.cpp
  ply_io.cpp
  rigid_transform.cpp
  matrix_text.cpp
  camera.cpp
  depth_image.cpp
  mask_image.cpp
  kd_tree.cpp
  nearest_grid.cpp
  radius_grid.cpp
  density_filter.cpp
  kabsch.cpp
  target_normals.cpp
  trimmed_icp.cpp
  registration.cpp
  registration_report.cpp
  reconstruction_scale.cpp
  scene_points.cpp
  pixel_components.cpp
  support_plane.cpp
  object_proposals.cpp
  point_image_render.cpp
  json_writer.cpp
  colour_histogram.cpp
  anchor_pose_estimation.cpp
  colour_split.cpp
  goal_stage.cpp
  goal_workspace.cpp
  goal_outputs.cpp
  consistency_monitor.cpp
)
target_include_directories(i2a_goal PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(i2a_goal SYSTEM PRIVATE ${I2A_NANOFLANN_INCLUDE})
target_link_libraries(i2a_goal
  PUBLIC i2a_common Eigen3::Eigen opencv_core opencv_imgproc opencv_imgcodecs Threads::Threads
  PRIVATE i2a_warnings)
