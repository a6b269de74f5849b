#pragma once

#include <string>

#include <opencv2/core.hpp>

#include "vision/stereo_calibration.h"

namespace teleop::vision {

/// Frame rate of every synthetic scenario, Hz: frame i has stamp_ns = i * 1e9 / 30.
constexpr double kSyntheticFps = 30.0;

/// Default image size of the synthetic rig.
constexpr int kSyntheticWidth = 1280, kSyntheticHeight = 720;

/// The exact calibration of the synthetic stereo rig (left camera frame, metres):
/// at 1280x720 f ~ 1000 px, principal point a few px off centre, k1 ~ -0.12, k2 ~ 0.05,
/// small p1 p2; the right camera ~0.12 m to the right (T ~ (-0.12, 0, 0)) with a
/// rotation of ~0.8 deg. Other sizes keep the horizontal field of view: focal lengths
/// and principal point scale with width / 1280, the principal point stays near the
/// centre. R1 R2 P1 P2 Q come from cv::stereoRectify (CALIB_ZERO_DISPARITY, alpha 0).
/// rms = epipolar_error = 0, pairs_used = 0, board 9x6 with 0.025 m squares.
/// Throws std::invalid_argument for sizes under 160x120 or above 7680x4320.
StereoCalibration SyntheticRigCalibration(cv::Size image_size = {kSyntheticWidth, kSyntheticHeight});

/// Parses "WxH" (e.g. "1280x720"); throws std::invalid_argument with the expected form.
cv::Size ParseImageSize(const std::string& text);

}  // namespace teleop::vision
