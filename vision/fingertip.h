#pragma once

#include <array>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace teleop::vision {

/// One marker found in one image (the paper's position + shape identification).
struct MarkerDetection {
  int edges = 0;                     ///< polygon edge count, 3..8
  cv::Point2d centroid_px;           ///< sub-pixel, grey-level weighted, distorted image coords
  std::vector<cv::Point2f> outline;  ///< polygon vertices, px
  double area_px = 0.0;
};

/// The markers of one image.
using MarkerList = std::vector<MarkerDetection>;

/// Why a dark candidate with a white ring around it was not taken for a marker.
enum class MarkerRefusal {
  kNotOnPatch,  ///< no white patch brighter than its surroundings (dark clutter on grey)
  kOccluded,    ///< the patch is not whole around it or the outline is cut: partly covered
  kNotPolygon,  ///< the outline is not a regular polygon of 3..8 edges
};

/// A short name of `refusal` for users: "not on a white patch", "occluded", "not a polygon".
const char* MarkerRefusalName(MarkerRefusal refusal);

/// A candidate refused by MarkerDetector, with where and why (for overlays and reports).
struct RefusedMarker {
  cv::Point2d centre_px;  ///< centroid of the dark region, distorted image coords
  MarkerRefusal reason = MarkerRefusal::kNotPolygon;
};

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
  bool detected = false;               ///< seen and matched in both images
  std::array<double, 3> position_m{};  ///< valid only when detected
  std::array<double, 2> left_px{}, right_px{};
  double epipolar_px = 0.0;  ///< epipolar residual of the pair, px
};

}  // namespace teleop::vision
