add_library(teleop_urdf
  hand_limits.cpp
  hand_model.cpp
  hand_validation.cpp
  urdf_loader.cpp)
target_include_directories(teleop_urdf PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(teleop_urdf PUBLIC Eigen3::Eigen PRIVATE teleop_options ${urdfdom_LIBRARIES})
target_include_directories(teleop_urdf PRIVATE ${urdfdom_INCLUDE_DIRS})
