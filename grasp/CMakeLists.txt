add_library(teleop_grasp
  grasp_quality.cpp)
target_include_directories(teleop_grasp PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(teleop_grasp PUBLIC teleop_urdf Eigen3::Eigen PRIVATE teleop_options Qhull::qhull_r)
