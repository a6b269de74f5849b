file(GLOB teleop_mapping_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(teleop_mapping ${teleop_mapping_sources})
target_include_directories(teleop_mapping PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(teleop_mapping PUBLIC teleop_urdf Eigen3::Eigen PRIVATE teleop_options)
