# The command line: main wires the libraries; one file per command.
add_library(teleop_cli
  args.cpp
  cmd_bench.cpp
  cmd_calibrate.cpp
  cmd_cert.cpp
  cmd_grasp.cpp
  cmd_hand.cpp
  hand_rehearsal.cpp
  cmd_markers.cpp
  cmd_render.cpp
  cmd_serve.cpp
  cmd_track.cpp)
target_include_directories(teleop_cli PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(teleop_cli
  PUBLIC teleop_net teleop_app teleop_bench
  PRIVATE teleop_common teleop_options)

add_executable(bh4-teleop main.cpp)
target_link_libraries(bh4-teleop PRIVATE teleop_cli teleop_common teleop_options)
install(TARGETS bh4-teleop RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
