#pragma once

#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "vision/fingertip.h"
#include "vision/marker_detector.h"
#include "vision/marker_tracks.h"
#include "vision/stereo_calibration.h"
#include "vision/stereo_frame.h"
#include "vision/windowed_detector.h"

namespace teleop::vision {

/// Tuning of StereoMatcher.
struct MatcherOptions {
  /// A left/right pair is accepted only if its symmetric epipolar distance (undistorted
  /// pixels) is at most this.
  double max_epipolar_px = 3.0;
  /// Triangulated depth (left camera z, m) must lie in this range.
  double min_depth_m = 0.05, max_depth_m = 5.0;
};

/// F = M2^-T [T]x R M1^-1 of a rig (maps undistorted left pixels to right epipolar lines).
cv::Matx33d FundamentalFromRig(const cv::Matx33d& M1, const cv::Matx33d& M2, const cv::Matx33d& R,
                               const cv::Vec3d& T);

/// Symmetric epipolar distance (px) of undistorted pixel points: the mean of the
/// distances of each point to the other's epipolar line.
double EpipolarDistancePx(const cv::Matx33d& F, const cv::Point2d& left_px,
                          const cv::Point2d& right_px);

/// Triangulates a point seen at normalized (undistorted, K^-1) coordinates by the left
/// camera [I|0] and the right camera [R|T]: linear DLT, then Gauss-Newton on the
/// reprojection error weighted by the focal lengths `focal_left`/`focal_right` (px).
/// Returns false (and leaves `point_left_m`) if the rays are parallel or the point is not
/// in front of both cameras. The point is in the left camera frame, in T's unit.
bool TriangulatePoint(const cv::Matx33d& R, const cv::Vec3d& T, const cv::Point2d& left_normalized,
                      const cv::Point2d& right_normalized, double focal_left, double focal_right,
                      cv::Vec3d* point_left_m);

/// Pairs the markers of a stereo image pair into fingertips (the paper's shape matching):
/// same edge count (per the finger table), checked by the epipolar constraint on
/// undistorted centroids; among several candidates the pair with the smallest
/// epipolar residual wins. A finger seen in one image only is not detected.
class StereoMatcher {
 public:
  /// Throws std::invalid_argument on a malformed calibration (M1/M2/R 3x3, T 3 values)
  /// or finger table (names empty or repeated, edge counts outside 3..8 or repeated).
  StereoMatcher(const StereoCalibration& calibration,
                std::vector<FingerMarker> fingers = DefaultFingerMarkers(),
                MatcherOptions options = {});

  /// One observation per finger of the table, in table order (detected or not).
  std::vector<FingertipObservation> Match(const MarkerList& left, const MarkerList& right) const;

  /// The finger table.
  const std::vector<FingerMarker>& fingers() const { return fingers_; }

 private:
  std::vector<cv::Point2d> Normalized(const MarkerList& markers, const cv::Mat& M,
                                      const cv::Mat& D) const;

  std::vector<FingerMarker> fingers_;
  MatcherOptions options_;
  cv::Mat M1_, D1_, M2_, D2_;
  cv::Matx33d K1_, K2_, R_, F_;
  cv::Vec3d T_;
};

/// What became of one stereo pair in StereoTracker::Process.
enum class StereoStatus {
  kOk,             ///< detected, matched, triangulated (each finger detected or not)
  kBadImages,      ///< an image is empty or not 8-bit grey/BGR/BGRA, or the sizes differ: nothing
                   ///< detected
  kWrongSize,      ///< the images are not the calibration's size: nothing detected
  kNotCalibrated,  ///< markers detected, nothing triangulated (no calibration yet)
};

/// One stereo pair's fingertips and detections (StereoTracker::Process).
struct StereoResult {
  StereoStatus status = StereoStatus::kOk;
  std::string reason;  ///< why, for a user, when status is not kOk; else empty
  /// One per finger of the table, in table order; none detected unless status is kOk.
  std::vector<FingertipObservation> fingertips;
  MarkerList left_markers, right_markers;  ///< every marker found in each image
  /// The dark candidates each image's detector refused, with why (MarkerDetector::refused()).
  std::vector<RefusedMarker> left_refused, right_refused;
  double detect_us = 0.0;  ///< wall time of detection, both images
  double match_us = 0.0;   ///< wall time of matching + triangulation

  bool ok() const { return status == StereoStatus::kOk; }
  /// The images could not be used at all (kBadImages, kWrongSize).
  bool images_refused() const {
    return status == StereoStatus::kBadImages || status == StereoStatus::kWrongSize;
  }
};

/// Throws std::invalid_argument unless every finger has a non-empty name of its own and an
/// edge count of its own in 3..8.
void CheckFingerTable(const std::vector<FingerMarker>& fingers);

/// The vision step of a frame, the one entry point the pipeline and the benchmarks call:
/// detect (left) + detect (right) + match + triangulate. Without a calibration it detects
/// only. Not thread-safe (the detectors keep work buffers).
class StereoTracker {
 public:
  /// Uncalibrated (detects, never triangulates) until SetCalibration. Throws
  /// std::invalid_argument on a bad finger table (CheckFingerTable) or detector options.
  explicit StereoTracker(std::vector<FingerMarker> fingers = DefaultFingerMarkers(),
                         MarkerDetectorOptions detector_options = {});
  /// Calibrated. Throws std::invalid_argument as StereoMatcher and MarkerDetector do.
  StereoTracker(const StereoCalibration& calibration,
                std::vector<FingerMarker> fingers = DefaultFingerMarkers(),
                MarkerDetectorOptions detector_options = {}, MatcherOptions matcher_options = {});

  /// Uses `calibration` from the next pair on. Throws std::invalid_argument as
  /// StereoMatcher does (nothing changes then).
  void SetCalibration(const StereoCalibration& calibration, MatcherOptions matcher_options = {});

  /// Fingertips of one stereo pair (left camera frame, m; images 8-bit grey, BGR or BGRA).
  /// A pair that cannot be used (empty, another pixel type, sizes differ, not the
  /// calibration's size) is a status with a reason, never a throw. Keeps no state.
  StereoResult Process(const cv::Mat& left, const cv::Mat& right);
  /// The same for one frame of a sequence, with its capture stamps: each camera's markers
  /// feed its image tracks (MarkerTracks), and when the cameras exposed apart
  /// (frame.skew_ns) the earlier image's markers are carried along their tracks to the
  /// later image's stamp before matching, so the fingertips are those at frame.stamp_ns.
  StereoResult Process(const StereoFrame& frame);
  /// Forgets the image tracks (a new sequence).
  void ResetTracks();
  /// Where Process(frame) searches from the next frame on (WindowedDetector); forgets the
  /// tracks. Throws std::invalid_argument as WindowedDetector does (nothing changes then).
  void SetWindowOptions(const WindowOptions& options);
  /// Each camera's search (its windows, tracks and whether the last pass was full-frame).
  const WindowedDetector& left_search() const { return left_search_; }
  const WindowedDetector& right_search() const { return right_search_; }

  bool calibrated() const { return matcher_.has_value(); }
  /// The finger table.
  const std::vector<FingerMarker>& fingers() const { return fingers_; }

 private:
  /// A result of `status` with no finger detected.
  StereoResult Undetected(StereoStatus status, std::string reason) const;

  /// Checks the images; a result with the refusal when they cannot be used.
  std::optional<StereoResult> Refusal(const cv::Mat& left, const cv::Mat& right) const;
  /// Matches (when calibrated) markers already in `result`; `left`, `right`: the markers
  /// to match (result's own, or carried across a skew).
  void MatchInto(StereoResult& result, const MarkerList& left, const MarkerList& right) const;

  std::vector<FingerMarker> fingers_;
  cv::Size image_size_;
  WindowedDetector left_search_, right_search_;
  std::optional<StereoMatcher> matcher_;
};

}  // namespace teleop::vision
