#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <opencv2/core.hpp>
#include <string>
#include <utility>
#include <vector>

#include "vision/calibration.h"
#include "vision/stereo_calibration.h"
#include "vision/synthetic_source.h"

namespace teleop::vision {

/// What MeasureAccuracy renders and how it scores it.
struct AccuracyOptions {
  /// Synthetic scenarios tracked (demo = idle, button-press, pinch, each frame its own noise).
  std::vector<std::string> scenarios{"demo"};
  /// Frames tracked per scenario, spread evenly over one play (0: every frame).
  int frames_per_scenario = 0;
  cv::Size image_size{1280, 720};
  /// A marker counts as visible if its true centre projects at least this far inside
  /// both images, px.
  double visibility_margin_px = 30.0;
  /// Identity test radius: wrong if > this from its own truth and < this from another's, m.
  double identity_radius_m = 0.010;
  /// Exposure and camera skew of the rendered frames (default: the scenario's exposure,
  /// synchronised cameras).
  SyntheticTiming timing;
  /// Carry the earlier camera's markers across the skew (StereoTracker::Process of the
  /// frame); false: match them as if the cameras had exposed together.
  bool carry_across_skew = true;
  /// Called after each tracked frame with the frames tracked so far and the total (e.g. a
  /// progress display); empty: not called.
  std::function<void(int64_t done, int64_t total)> on_frame;
};

/// 3D error of one finger over a run, mm.
struct FingerError {
  int visible = 0, detected = 0;
  double mean_mm = 0.0, max_mm = 0.0;
  std::string worst_frame;  ///< "scenario#frame" of the largest error
};

/// Tracking figures of one run with one calibration.
struct TrackingFigures {
  int frames = 0;
  int markers_visible = 0;
  int markers_detected = 0;  ///< detected among the visible
  int false_detections = 0;  ///< detected while not visible (or without truth)
  int identity_errors = 0;
  double mean_mm = 0.0, p95_mm = 0.0, max_mm = 0.0;  ///< 3D error of the detected visible markers
  double detection_rate = 0.0;                       ///< detected / visible
  double mean_depth_m = 0.0;                         ///< mean true z of the visible markers
  std::map<std::string, FingerError> fingers;
};

/// The whole accuracy report: tracking with the board-estimated calibration, the same
/// with the exact (known) rig, and the estimated calibration against the true rig.
struct AccuracyReport {
  TrackingFigures estimated, known;
  double calibration_rms_px = 0.0, calibration_epipolar_px = 0.0;
  int calibration_pairs = 0;
  std::string calibration_model;    ///< the distortion model the solve chose
  double predicted_error_mm = 0.0;  ///< the calibration report's predicted 3D error at 0.5 m
  std::vector<std::string> calibration_warnings;
  double baseline_error_mm = 0.0;   ///< | |T_est| - |T_true| |
  double focal_error_px = 0.0;      ///< largest |f_est - f_true| over fx fy of both cameras
  double rotation_error_deg = 0.0;  ///< angle of R_est * R_true^T
};

/// Board pairs `render` writes to calib/ (board poses 0..19 of the calibration scenario).
constexpr int kSyntheticBoardPairs = 20;

/// The kSyntheticBoardPairs rendered (left, right) board images of the calibration
/// scenario at `image_size`, as `render` writes them to calib/.
std::vector<std::pair<cv::Mat, cv::Mat>> RenderSyntheticBoardPairs(cv::Size image_size);

/// Calibrates the synthetic rig of `image_size` from the 20 rendered board pairs of the
/// calibration scenario (the images `render` writes to calib/) and, with
/// `every_nth_frame` > 0, also every n-th frame of that scenario (the board moving
/// between its poses): StereoCalibrator with real corner detection, with its report.
/// Throws std::runtime_error if the solve fails.
CalibrationResult CalibrateFromSyntheticBoards(cv::Size image_size, int every_nth_frame = 0);

/// Frames of the calibration scenario MeasureAccuracy calibrates from: every third, plus the
/// 20 held poses (120 board pairs). With the 20 held poses alone the board-calibrated error
/// is 3.8x the exact-calibration error (0.168 against 0.044 mm mean, principal point 0.28 px off).
constexpr int kAccuracyBoardEveryNth = 3;

/// Renders the frames of `options.scenarios`, tracks each with StereoTracker under
/// `calibration` and scores the fingertips against the renderer's truth.
TrackingFigures MeasureTracking(const StereoCalibration& calibration,
                                const AccuracyOptions& options);

/// Tracking of the fast scenarios (fast-tap, fast-pinch, every frame, 8 ms exposure blur)
/// with the exact rig: cameras synchronised, the right one `skew_s` later with the skew
/// carried across, and the same without.
struct FastMotionReport {
  double skew_s = 0.0;
  TrackingFigures synced, skewed, skewed_uncorrected;
};

/// Measures a FastMotionReport at `image_size` (`on_frame` as in AccuracyOptions).
FastMotionReport MeasureFastMotion(cv::Size image_size = {1280, 720}, double skew_s = 0.005,
                                   std::function<void(int64_t, int64_t)> on_frame = {});

/// CalibrateFromSyntheticBoards (kAccuracyBoardEveryNth), then MeasureTracking with that
/// calibration and with the known rig (each frame is rendered once and tracked twice). Progress
/// goes to stderr.
AccuracyReport MeasureAccuracy(const AccuracyOptions& options = {});

}  // namespace teleop::vision
