add_library(teleop_common atomic_file.cpp data_paths.cpp progress.cpp)
target_include_directories(teleop_common PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(teleop_common PRIVATE teleop_options)
