# The application: pipeline, configuration, services, recording, robot output. It reaches
# the network only through server/api (Publisher, Controller).
add_library(teleop_app
  board_preview.cpp
  camera_info.cpp
  command_queue.cpp
  config.cpp
  frame_publisher.cpp
  grasp_library.cpp
  grasp_monitor.cpp
  grasp_quality_worker.cpp
  grasp_trajectory.cpp
  histogram.cpp
  mcap_recording.cpp
  mcap_writer.cpp
  pipeline.cpp
  pipeline_journal.cpp
  pipeline_json.cpp
  recorder.cpp
  recording_publisher.cpp
  robot_output.cpp
  robot_output_bridge.cpp
  robot_output_config.cpp
  scene_objects_json.cpp
  source_supervisor.cpp
  teleop_system.cpp
  teleop_system_grasps.cpp
  teleop_system_recording.cpp
  teleop_system_services.cpp)
target_include_directories(teleop_app PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(teleop_app
  PUBLIC teleop_api teleop_common teleop_urdf teleop_vision teleop_mapping teleop_grasp Eigen3::Eigen ${OpenCV_LIBS}
         nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE teleop_options)
