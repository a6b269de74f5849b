#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "vision/calibration_model.h"
#include "vision/stereo_calibration.h"

namespace teleop::vision {

/// One camera's part of the calibration report.
struct CameraReport {
  std::string camera;       ///< "left" or "right"
  IntrinsicsFit fit;        ///< chosen model, intrinsics, std devs, per-model scores, board poses
  int views_tilted = 0;     ///< boards tilted >= kTiltedViewDeg from fronto-parallel
  int views_turned_lr = 0;  ///< boards turned >= kTurnedViewDeg about the image's vertical axis
  int views_turned_ud = 0;  ///< boards turned >= kTurnedViewDeg about the image's horizontal axis
  /// Image corners (top-left, top-right, bottom-left, bottom-right) some board corner reached:
  /// within the outer third of the image on both axes.
  std::vector<std::string> corners_reached;
};

/// What the calibration can be trusted for, and what to add when it cannot.
struct CalibrationReport {
  CameraReport left, right;
  double working_distance_m = 0.5;  ///< depth the predicted error is for
  /// Predicted 3D error at the working distance, mm (RMS over a 3x3 grid of points in view):
  /// the grouped jackknife of the stereo solve over the board views
  /// (JackknifeTriangulationErrorMm), or, when that cannot run, the intrinsics' std devs
  /// propagated through triangulation (PredictedTriangulationErrorMm, several times high:
  /// the stereo solve's R and T absorb much of an intrinsic error).
  double predicted_error_mm = 0.0;
  /// How predicted_error_mm was found: "jackknife over N groups of views" or "intrinsics'
  /// std devs".
  std::string predicted_by;
  std::vector<std::string> warnings;  ///< each says what is unconstrained and which views to add
};

/// A board counts as tilted from this angle between its normal and the optical axis, deg.
constexpr double kTiltedViewDeg = 15.0;
/// A board counts as turned left/right (up/down) from this angle about that axis, deg.
constexpr double kTurnedViewDeg = 10.0;
/// Fewest tilted views that constrain the focal length (Zhang's method needs non-parallel boards).
constexpr int kMinTiltedViews = 3;
/// Warn when a focal length's std dev exceeds this fraction of it.
constexpr double kMaxFocalStdFraction = 0.005;
/// Warn when a principal point coordinate's std dev exceeds this, px.
constexpr double kMaxPrincipalStdPx = 1.0;

/// The view geometry of `fit` (tilts, image corners reached by `views`, distorted px).
CameraReport DescribeCamera(const std::string& camera, const IntrinsicsFit& fit,
                            const std::vector<std::vector<cv::Point2f>>& views,
                            cv::Size image_size);

/// The warnings for one camera: too few tilted views, no board turned left/right or
/// up/down, image corners never reached, std devs of f or the principal point too large.
std::vector<std::string> CameraWarnings(const CameraReport& camera);

/// RMS 3D error, mm, that the std devs (`left_std`, `right_std`: IntrinsicsFit::std_devs)
/// of the intrinsics of `calibration` cause at `distance_m` from the left camera:
/// first-order propagation, each parameter independent, over a 3x3 grid of points in the
/// middle half of the left image that both cameras see. Throws std::invalid_argument for
/// a distance <= 0.
double PredictedTriangulationErrorMm(const StereoCalibration& calibration,
                                     const std::vector<double>& left_std,
                                     const std::vector<double>& right_std, double distance_m);

/// RMS 3D error, mm, at `distance_m` from the left camera that the board views' own noise
/// leaves in `calibration`, by the grouped jackknife: `without_group` (G >= 2) are the rig
/// solved again, each without one of G groups of the views. The 3x3 grid points of
/// PredictedTriangulationErrorMm, at the pixels `calibration` sees them, are triangulated
/// with each; per point the variance is (G-1)/G times the sum of squared distances from
/// their mean. 0 with fewer than 2 solutions. Throws std::invalid_argument for a distance
/// <= 0.
double JackknifeTriangulationErrorMm(const StereoCalibration& calibration,
                                     const std::vector<StereoCalibration>& without_group,
                                     double distance_m);

}  // namespace teleop::vision
