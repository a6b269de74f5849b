file(GLOB teleop_server_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM teleop_server_sources ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
add_library(teleop_server ${teleop_server_sources})
target_include_directories(teleop_server PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(teleop_server
  PUBLIC teleop_urdf teleop_vision teleop_mapping Boost::headers nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE teleop_options opencv_aruco)
target_compile_definitions(teleop_server PUBLIC
  TELEOP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  TELEOP_WEB_DIR="${PROJECT_SOURCE_DIR}/web"
  TELEOP_DEFAULT_URDF="${PROJECT_SOURCE_DIR}/urdf/bh4.urdf")

add_executable(bh4-teleop main.cpp)
target_link_libraries(bh4-teleop PRIVATE teleop_server teleop_options)
