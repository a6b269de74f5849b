#pragma once

#include <array>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace teleop::vision {

/// One marker found in one image (the paper's position + shape identification).
struct MarkerDetection {
  int edges = 0;                    ///< polygon edge count, 3..8
  cv::Point2d centroid_px;          ///< sub-pixel, grey-level weighted, distorted image coords
  std::vector<cv::Point2f> outline; ///< polygon vertices, px
  double area_px = 0.0;
};

/// The markers of one image.
using MarkerList = std::vector<MarkerDetection>;

/// The finger <-> marker table entry.
struct FingerMarker {
  std::string finger;  ///< "thumb", "index", ...
  int edges = 0;       ///< its marker's edge count
};

/// Default table: thumb 3, index 4, middle 5, ring 6 (DESIGN.md §4).
std::vector<FingerMarker> DefaultFingerMarkers();

/// One finger's stereo observation, in the left camera frame.
struct FingertipObservation {
  std::string finger;
  int edges = 0;
  bool detected = false;                 ///< seen and matched in both images
  std::array<double, 3> position_m{};    ///< valid only when detected
  std::array<double, 2> left_px{}, right_px{};
  double epipolar_px = 0.0;              ///< epipolar residual of the pair, px
};

}  // namespace teleop::vision
