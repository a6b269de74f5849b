#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "vision/synthetic_raster.h"
#include "vision/synthetic_world.h"

namespace teleop::vision {

/// A printed chessboard: inner corners, square size and white margin (squares).
struct BoardGeometry {
  int cols = 9, rows = 6;       ///< inner corners
  double square_m = 0.025;
  double margin_squares = 1.0;  ///< white border around the 10x7 squares
};

/// The four outer corners of the board's white area, board frame (m).
std::vector<cv::Point3d> BoardOutline(const BoardGeometry& board);

/// Draws the board at `pose` (camera_from_board, left camera frame) into `image`
/// (CV_8UC1) through `view`: squares projected with distortion, anti-aliased
/// (exact pixel coverage), lit like the scene, then blurred with `blur_sigma`.
void DrawBoard(cv::Mat& image, const SyntheticView& view, const SyntheticBoardPose& pose,
               const BoardGeometry& board, double blur_sigma);

}  // namespace teleop::vision
