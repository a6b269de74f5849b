#pragma once

#include <opencv2/core.hpp>
#include <opencv2/core/affine.hpp>
#include <optional>
#include <string>
#include <vector>

#include "vision/calibration_report.h"
#include "vision/stereo_calibration.h"

namespace teleop::vision {

/// Fewest board pairs StereoCalibrator::Solve accepts. On the opencv-doc pairs, 2 pairs
/// give a wrong distortion (k3 near 8) and 3 a 1% focal error; the sample uses 13.
constexpr int kMinCalibrationPairs = 4;

/// A chessboard found in one image.
struct BoardObservation {
  cv::Size board;                    ///< inner corners, cols x rows
  cv::Size image_size;               ///< size of the image it was found in, px
  std::vector<cv::Point2f> corners;  ///< sub-pixel corners, row by row, distorted px
};

/// Finds a chessboard of `board` inner corners (cols x rows) in an 8-bit grey or BGR
/// image: cv::findChessboardCorners (adaptive threshold, normalized image) then
/// cornerSubPix. `fast_check` quickly rejects images without a board (live frames).
/// Returns nullopt if no complete board is found.
std::optional<BoardObservation> DetectBoard(const cv::Mat& image, cv::Size board,
                                            bool fast_check = false);

/// The board's inner corners in the board frame, metres: origin at the first corner,
/// x along a row (cols), y down the columns (rows), z = 0 on the board.
std::vector<cv::Point3f> BoardPoints(cv::Size board, double square_size);

/// Calibration-wizard progress like ROS camera_calibration: how much of each range
/// the accepted boards span, 0..1 (x and y position, size, skew of the left board).
struct CalibrationCoverage {
  double x = 0.0, y = 0.0, size = 0.0, skew = 0.0;
  /// True when all four reach 1 or at least 40 pairs were taken (ROS rule).
  bool good_enough = false;
};

/// Why AddPair took or skipped a pair.
enum class PairStatus {
  kAdded,
  kUnreadable,     ///< an image is empty or not 8-bit 1/3 channels
  kSizesDiffer,    ///< left and right sizes differ
  kSizeChanged,    ///< differs from the size of the earlier pairs
  kNotFoundLeft,   ///< board not found in the left image
  kNotFoundRight,  ///< board not found in the right image
  kNotFoundBoth,   ///< board found in neither image
};

/// Outcome of StereoCalibrator::AddPair.
struct PairResult {
  PairStatus status = PairStatus::kAdded;
  std::string reason;  ///< human-readable, empty when added
  bool added() const { return status == PairStatus::kAdded; }
};

/// One accepted stereo pair of board observations.
struct BoardPair {
  BoardObservation left, right;
};

/// A solved rig with the report of how far to trust it.
struct CalibrationResult {
  StereoCalibration calibration;
  CalibrationReport report;
};

/// Collects board pairs (from files or a live source) and solves the stereo rig:
/// FitIntrinsics per camera, one distortion model for the rig (ChooseRigModel on the
/// cameras' held-out errors), cv::stereoCalibrate (CALIB_FIX_INTRINSIC, and
/// CALIB_USE_INTRINSIC_GUESS with that model: the lower RMS wins),
/// cv::stereoRectify. Not thread-safe: a server sharing one instance between requests
/// must lock it.
class StereoCalibrator {
 public:
  /// `board` inner corners (cols x rows, each >= 2), `square_size_m` > 0; throws
  /// std::invalid_argument otherwise. `fast_check` is passed to DetectBoard.
  explicit StereoCalibrator(cv::Size board = {9, 6}, double square_size_m = 0.025,
                            bool fast_check = false);

  /// Detects the board in both images and keeps the pair if found in both. The right
  /// corners are renumbered if the two images numbered the board from opposite ends.
  PairResult AddPair(const cv::Mat& left, const cv::Mat& right);
  /// The accepted pairs, in order.
  const std::vector<BoardPair>& pairs() const { return pairs_; }
  /// Forgets every pair.
  void Clear() { pairs_.clear(); }
  /// Coverage of the accepted pairs (all zero when none).
  CalibrationCoverage Coverage() const;
  /// Solves the rig from the accepted pairs. Throws std::runtime_error with fewer than
  /// kMinCalibrationPairs pairs or if the solve fails (non-finite result).
  StereoCalibration Solve() const;
  /// Solve, plus the report: per-camera model scores and std devs, the predicted 3D error
  /// at `working_distance_m` (> 0, else std::invalid_argument) and the view warnings.
  CalibrationResult SolveWithReport(double working_distance_m = 0.5) const;

  /// Inner corners of the board, cols x rows.
  cv::Size board() const { return board_; }
  /// Board square size, metres.
  double square_size_m() const { return square_size_m_; }

 private:
  cv::Size board_;
  double square_size_m_;
  bool fast_check_;
  std::vector<BoardPair> pairs_;
};

/// Mean epipolar error, px, of corresponding distorted points: for each pair the mean
/// of its two distances to the other's epipolar line (undistorted with P = M, lines
/// from F), as in OpenCV's stereo_calib sample (which reports the sum of the two).
double MeanEpipolarError(const StereoCalibration& calibration, const std::vector<BoardPair>& pairs);

/// Pose of a detected board in a calibrated camera.
struct BoardPose {
  cv::Affine3d camera_from_board;  ///< board frame (BoardPoints) -> camera frame, metres
  double reprojection_rms_px = 0.0;
};

/// Board pose from one image of a calibrated camera (intrinsics `camera_matrix`,
/// `distortion`): DetectBoard then planar solvePnP refined by Levenberg-Marquardt.
/// nullopt when no board is seen. Throws std::invalid_argument on bad arguments.
std::optional<BoardPose> EstimateBoardPose(const cv::Mat& image, const cv::Mat& camera_matrix,
                                           const cv::Mat& distortion, cv::Size board,
                                           double square_size_m);

/// Board pose in the left camera frame of `calibration` (its board and square size)
/// from a left image ("place the board where the palm rests").
std::optional<BoardPose> EstimateBoardPose(const cv::Mat& left_image,
                                           const StereoCalibration& calibration);

}  // namespace teleop::vision
