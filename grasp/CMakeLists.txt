add_library(teleop_grasp
  grasp_quality.cpp
  hand_collision.cpp
  link_stop.cpp
  mesh_depth.cpp
  mesh_file.cpp
  object.cpp)
target_include_directories(teleop_grasp PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(teleop_grasp PRIVATE ${urdfdom_INCLUDE_DIRS})
target_link_libraries(teleop_grasp PUBLIC teleop_urdf Eigen3::Eigen
  PRIVATE teleop_options Qhull::qhull_r fcl ${urdfdom_LIBRARIES})
