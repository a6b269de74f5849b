#pragma once

#include <vector>

#include <opencv2/core.hpp>

namespace teleop::vision {

/// One synthetic camera: intrinsics, distortion and its pose (camera_from_left).
struct SyntheticView {
  cv::Mat K, D;        ///< 3x3 and 1x5, CV_64F
  cv::Mat rvec, tvec;  ///< camera_from_left (zero for the left camera)
  cv::Size size;       ///< image size, px
};

/// Projects left-camera-frame points (m) through `view`, with lens distortion.
std::vector<cv::Point2d> ProjectThrough(const SyntheticView& view, const std::vector<cv::Point3d>& points);

/// A filled region: one or more polygons (image px, sub-pixel) and its grey value.
struct RasterLayer {
  std::vector<std::vector<cv::Point2d>> polygons;
  double value = 0.0;
};

/// Paints `layers` in order into `image` (CV_8UC1) inside `roi`, anti-aliased by the
/// exact area coverage of each pixel (signed-area accumulation; the polygons of one
/// layer must not overlap). Pixel centres are at integer coordinates.
void PaintCoverage(cv::Mat& image, cv::Rect roi, const std::vector<RasterLayer>& layers);

/// Gaussian blur of `image` inside `roi` (using the pixels around it).
void BlurRegion(cv::Mat& image, cv::Rect roi, double sigma);

/// Bounding box (px, with `margin`) of `points`, clipped to `size`; empty if outside.
cv::Rect BoundsOf(const std::vector<cv::Point2d>& points, int margin, cv::Size size);

/// Lighting factor at a pixel: a left-to-right and top-to-bottom gradient, ~0.65..1.1.
double Lighting(cv::Point2d pixel, cv::Size size);

}  // namespace teleop::vision
