add_library(teleop_vision
  accuracy.cpp
  accuracy_calibration.cpp
  calibration.cpp
  calibration_model.cpp
  calibration_report.cpp
  encoded_image.cpp
  fingertip.cpp
  frame_source.cpp
  image_folder_source.cpp
  marker_coarse.cpp
  marker_detector.cpp
  marker_drawing.cpp
  marker_refiner.cpp
  marker_refiner_checks.cpp
  marker_shape.cpp
  marker_smear.cpp
  marker_sheet.cpp
  marker_tracks.cpp
  opencv_threads.cpp
  stereo_calibration.cpp
  stereo_matcher.cpp
  synthetic_board.cpp
  synthetic_raster.cpp
  synthetic_renderer.cpp
  synthetic_rig.cpp
  synthetic_source.cpp
  synthetic_world.cpp
  video_source.cpp
  windowed_detector.cpp)
target_include_directories(teleop_vision PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(teleop_vision
  PUBLIC ${OpenCV_LIBS} Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE teleop_common teleop_options)
