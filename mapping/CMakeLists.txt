add_library(teleop_mapping
  auto_home.cpp
  ik.cpp
  ik_chain.cpp
  ik_group.cpp
  initializer.cpp
  one_euro_filter.cpp
  palm_frame.cpp
  palm_motion.cpp
  pinch_assist.cpp
  safety.cpp
  scene.cpp
  teleop_mapper.cpp
  teleop_mapper_settings.cpp
  trajectory_player.cpp)
target_include_directories(teleop_mapping PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(teleop_mapping PUBLIC teleop_urdf teleop_grasp Eigen3::Eigen PRIVATE teleop_options)
