#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "vision/fingertip.h"
#include "vision/synthetic_board.h"
#include "vision/synthetic_world.h"

namespace teleop::vision {

/// What goes on the printable sheet (A4 landscape, 297 x 210 mm).
struct MarkerSheetOptions {
  std::vector<FingerMarker> markers = DefaultFingerMarkers();  ///< at most 4 fit
  MarkerGeometry geometry;  ///< the same sizes as the synthetic markers
  BoardGeometry board;      ///< 9x6 inner corners, 25 mm squares (10x7 squares)
  double dpi = 300.0;       ///< PNG resolution
};

/// The sheet as an 8-bit grey image at `options.dpi`, true scale: the calibration
/// board (left), the fingertip markers on their white patches with a thin cut circle
/// (right column), every size printed, and a 100 mm check bar.
/// Throws std::invalid_argument if the board or the markers do not fit on A4.
cv::Mat MarkerSheetImage(const MarkerSheetOptions& options = {});

/// The same sheet as SVG in millimetre units (viewBox 0 0 297 210).
std::string MarkerSheetSvg(const MarkerSheetOptions& options = {});

/// Writes the sheet to `path`: PNG (with its dpi in a pHYs chunk) or SVG, by extension.
/// Throws std::invalid_argument for another extension, std::runtime_error if the file
/// cannot be written.
void WriteMarkerSheet(const std::string& path, const MarkerSheetOptions& options = {});

}  // namespace teleop::vision
