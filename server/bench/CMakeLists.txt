# Every benchmark and the accuracy report (`bh4-teleop bench`): the only user of ArUco.
add_library(teleop_bench
  bench_accuracy.cpp
  bench_clients.cpp
  bench_grasp.cpp
  bench_ik.cpp
  bench_loopback.cpp
  bench_network.cpp
  bench_soak.cpp
  bench_vision.cpp)
target_include_directories(teleop_bench PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(teleop_bench
  PUBLIC teleop_net teleop_app nlohmann_json::nlohmann_json
  PRIVATE teleop_common teleop_options opencv_aruco)
# bench --accuracy reads the POV-Ray frames of the source tree (null in its report without them).
set_source_files_properties(bench_accuracy.cpp PROPERTIES COMPILE_DEFINITIONS
  TELEOP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
