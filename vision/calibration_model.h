#pragma once

#include <opencv2/core.hpp>
#include <opencv2/core/affine.hpp>
#include <string>
#include <vector>

namespace teleop::vision {

/// Lens distortion models FitIntrinsics chooses from, simplest first.
enum class DistortionModel {
  kNone,      ///< pinhole, no distortion
  kK1,        ///< radial k1
  kK1K2,      ///< radial k1, k2
  kK1K2P1P2,  ///< radial k1, k2 and tangential p1, p2
  kRational,  ///< OpenCV's rational model: k1..k6, p1, p2
};

/// "none", "k1", "k1,k2", "k1,k2,p1,p2" or "rational".
std::string DistortionModelName(DistortionModel model);

/// The cv::calibrateCamera / cv::stereoCalibrate flags that fit exactly `model`'s
/// coefficients (the others held at zero).
int DistortionModelFlags(DistortionModel model);

/// Every model, simplest first.
std::vector<DistortionModel> AllDistortionModels();

/// Held-out reprojection error of one model over the board views: k-fold, the
/// intrinsics fitted to the other folds, each held-out view's pose to the view itself, px.
struct ModelScore {
  DistortionModel model = DistortionModel::kNone;
  double heldout_rms_px = 0.0;
};

/// How FitIntrinsics scores and chooses.
struct IntrinsicsOptions {
  /// Candidate models, simplest first (one: that model, still scored).
  std::vector<DistortionModel> models = AllDistortionModels();
  /// Folds of the cross-validation (at most one per view).
  int folds = 3;
  /// Views the cross-validation scores on, evenly spread (the chosen model is then fitted
  /// to all views): bounds the cost of scoring long captures.
  int max_scoring_views = 24;
  /// A simpler model wins if its held-out error is within this fraction of the best one's.
  double simpler_within = 0.005;
};

/// One camera's intrinsics from chessboard views, with the chosen distortion model.
struct IntrinsicsFit {
  DistortionModel model = DistortionModel::kNone;
  cv::Mat camera_matrix;  ///< 3x3 CV_64F, px
  cv::Mat distortion;     ///< 1x5 (1x8 for rational) CV_64F
  /// cv::calibrateCamera's standard deviations (Python: calibrateCameraExtended), 18 values: fx fy
  /// cx cy (px), k1 k2 p1 p2 k3 k4 k5 k6 s1 s2 s3 s4 tau_x tau_y; zero for coefficients not fitted.
  std::vector<double> std_devs;
  double rms_px = 0.0;                          ///< fit reprojection RMS of all views
  std::vector<ModelScore> scores;               ///< every model tried, simplest first
  std::vector<cv::Affine3d> camera_from_board;  ///< each view's board pose, metres
};

/// Fits every distortion model to the views (`views[i]` the corners of board `board`
/// with `square_size_m` squares, distorted px, in an image of `image_size`), scores each
/// by its k-fold held-out reprojection error (on at most max_scoring_views of them) and
/// fits the chosen one to all views.
/// Throws std::invalid_argument with fewer than 3 views, a view of the wrong size, fewer
/// than 2 folds or no candidate model; std::runtime_error if no model fits.
IntrinsicsFit FitIntrinsics(const std::vector<std::vector<cv::Point2f>>& views, cv::Size board,
                            double square_size_m, cv::Size image_size,
                            const IntrinsicsOptions& options = {});

/// The model of a rig of cameras scored on their own views: the lowest root-mean-square of
/// the cameras' held-out errors, a simpler model winning within `simpler_within` of it.
/// Each of `scores` lists the same models in the same order; throws std::invalid_argument
/// otherwise or when empty.
DistortionModel ChooseRigModel(const std::vector<std::vector<ModelScore>>& scores,
                               double simpler_within = 0.005);

}  // namespace teleop::vision
