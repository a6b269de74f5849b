# The interfaces both sides share: Controller, Publisher, and the service and topic tables.
# nlohmann only (checked by cmake/check_dependencies.cmake).
add_library(teleop_api services.cpp service_table.cpp)
target_include_directories(teleop_api PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(teleop_api PUBLIC nlohmann_json::nlohmann_json PRIVATE teleop_options)
