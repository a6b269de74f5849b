#pragma once

#include <opencv2/core.hpp>
#include <string>

namespace teleop::vision {

/// A calibrated stereo rig, as in OpenCV's stereo_calib sample (DESIGN.md §6).
/// Camera frame: the left camera's optical frame (x right, y down, z forward), metres.
struct StereoCalibration {
  cv::Size image_size;          ///< size of each camera image, pixels
  cv::Mat M1, D1, M2, D2;       ///< intrinsics (3x3 CV_64F) and distortion (1xN CV_64F)
  cv::Mat R, T;                 ///< right_from_left rotation (3x3) and translation (3x1, m)
  cv::Mat E, F;                 ///< essential and fundamental matrices (3x3)
  cv::Mat R1, R2, P1, P2, Q;    ///< rectification (3x3, 3x4, 3x4, 4x4)
  double rms = 0.0;             ///< stereo RMS reprojection error, px
  double epipolar_error = 0.0;  ///< mean epipolar error of the board corners, px
  int pairs_used = 0;
  int board_cols = 9, board_rows = 6;  ///< inner corners
  double square_size = 0.025;          ///< m

  /// Baseline length |T|, metres.
  double BaselineM() const;
};

/// Writes `calibration` to `path` (FileStorage, YAML or XML by extension), atomically:
/// a temp file in the same folder, then rename. Throws std::runtime_error on failure.
void SaveCalibration(const StereoCalibration& calibration, const std::string& path);

/// Reads and validates a calibration file: every key present with the right type and
/// shape. Throws std::runtime_error naming the file and the offending key.
StereoCalibration LoadCalibration(const std::string& path);

/// Throws std::runtime_error if the calibration was made for another image size.
void CheckImageSize(const StereoCalibration& calibration, cv::Size image_size);

/// Parses and validates a calibration held in memory (FileStorage YAML, XML or JSON
/// text, e.g. a REST upload). `name` appears in error messages. Same checks as
/// LoadCalibration; throws std::runtime_error naming `name` and the offending key.
StereoCalibration LoadCalibrationFromString(const std::string& text,
                                            const std::string& name = "uploaded calibration");

/// The calibration as FileStorage text; `format` is "yaml", "xml" or "json".
/// Throws std::runtime_error if the calibration is invalid, std::invalid_argument on
/// an unknown format.
std::string CalibrationToString(const StereoCalibration& calibration,
                                const std::string& format = "yaml");

/// Checks every field (shapes M1 3x3, D1 1xN with N in {4,5,8,12,14}, R 3x3 rotation,
/// T 3x1, ..., finite values, positive sizes). Throws std::runtime_error
/// "<where>: key '<key>' ...". Matrices must already be CV_64F.
void ValidateCalibration(const StereoCalibration& calibration, const std::string& where);

}  // namespace teleop::vision
