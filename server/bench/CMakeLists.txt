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
