#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>

#include "vision/stereo_calibration.h"

namespace teleop::server::app {

/// sensor_msgs/msg/CameraInfo of camera `camera` ("left": M1, D1, R1, P1; "right": M2, D2,
/// R2, P2) of `calibration`, for its images resized by `scale` (as cv::resize with fx = fy =
/// scale: width and height rounded, fx, fy scaled, a principal point c becoming
/// (c + 0.5) * scale - 0.5, P's Tx scaled with fx). header {stamp from `epoch_ns`,
/// frame_id camera_<camera>_optical_frame}; distortion_model "plumb_bob" (d padded to 5)
/// for up to 5 coefficients, else "rational_polynomial"; binning 0 and an empty roi (the
/// whole image). Throws std::invalid_argument for another camera name or scale <= 0.
nlohmann::json CameraInfoMsg(const vision::StereoCalibration& calibration,
                             const std::string& camera, double scale, int64_t epoch_ns);

}  // namespace teleop::server::app
