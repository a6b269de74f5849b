file(GLOB teleop_vision_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(teleop_vision ${teleop_vision_sources})
target_include_directories(teleop_vision PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(teleop_vision PUBLIC ${OpenCV_LIBS} Eigen3::Eigen nlohmann_json::nlohmann_json PRIVATE teleop_options)
