add_library(teleop_api INTERFACE)
target_include_directories(teleop_api INTERFACE ${PROJECT_SOURCE_DIR})
target_link_libraries(teleop_api INTERFACE nlohmann_json::nlohmann_json)
