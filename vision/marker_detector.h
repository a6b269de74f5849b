#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <span>
#include <vector>

#include "vision/fingertip.h"
#include "vision/marker_coarse.h"
#include "vision/marker_options.h"
#include "vision/marker_refiner.h"

namespace teleop::vision {

/// Markers whose coarse blob is at least this wide, px, are refined at half resolution.
constexpr double kHalveAbovePx = 40.0;

/// Finds fingertip markers (a black regular 3..8-gon on a white round patch) in one
/// 8-bit image. A coarse pass over a decimated copy finds dark blobs; full-resolution
/// work is done only in small regions around them: a local black/white level, the
/// paper's tests (centre and its 8-neighbourhood dark, surrounded by a larger white
/// area, whole and brighter than what surrounds it), a sub-pixel radial outline whose
/// dominant harmonic gives the edge count (after removing the affine distortion of a
/// tilted marker), and a grey-level weighted centroid. A marker over kHalveAbovePx across is
/// refined on a 2x2-mean copy of its region (its cost grows with its pixels; the centroid of
/// a 2x2 mean is that of the full image, and the marker is still >= 20 px across). Keeps work
/// buffers: not thread-safe, use one detector per thread.
class MarkerDetector {
 public:
  /// Throws std::invalid_argument on impossible options.
  explicit MarkerDetector(MarkerDetectorOptions options = {});

  /// Markers of `image` (CV_8UC1, CV_8UC3 BGR or CV_8UC4 BGRA), in no particular order.
  /// `motions` (px of `image`): the tracked fingers' motions, so that a marker smeared along
  /// its finger's motion is not refused as occluded (MarkerRefiner); none: every marker is
  /// judged as a still one. Throws std::invalid_argument on an empty image or another type.
  MarkerList Detect(const cv::Mat& image, std::span<const MarkerMotion> motions = {});

  /// The candidates the last Detect refused after finding a white ring around them
  /// (dark clutter on grey, partly covered markers, non-polygons), with the reason.
  const std::vector<RefusedMarker>& refused() const { return refused_; }

  /// The options in use.
  const MarkerDetectorOptions& options() const { return options_; }

 private:
  static MarkerDetectorOptions Checked(const MarkerDetectorOptions& options);
  void CoarsePass(const cv::Mat& grey);
  RefineOutcome Refine(const cv::Mat& grey, const MaskBlob& blob, MarkerDetection& marker);
  /// Refine on a 2x2-mean copy of `seed.roi` (a large marker), in full-image pixels.
  RefineOutcome RefineHalved(const cv::Mat& grey, MarkerSeed seed, MarkerDetection& marker);

  MarkerDetectorOptions options_;
  MarkerRefiner refiner_;
  MarkerRefiner half_refiner_;              // options_ with pixel sizes halved
  cv::Mat half_;                            // RefineHalved's decimated region
  std::vector<MarkerMotion> half_motions_;  // RefineHalved's motions, in half_'s pixels
  cv::Mat coarse_;                          // decimated grey
  cv::Mat tile_max_, tile_min_;             // local white / black per tile of coarse pixels
  cv::Mat dark_;                            // coarse dark mask
  cv::Mat grey_;                            // converted input when it is colour
  std::vector<uint8_t> threshold_row_;
  std::vector<uint8_t> work_;  // scratch of the coarse pass
  cv::Mat kernel_;             // the local levels' square
  MaskBlobWorkspace blob_work_;
  std::vector<MaskBlob> blobs_;
  std::vector<RefusedMarker> refused_;
  std::span<const MarkerMotion> motions_;  // the running Detect's
  RefusedMarker last_refused_;             // the last Refine's, when it refused
};

}  // namespace teleop::vision
