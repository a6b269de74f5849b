#pragma once

#include <vector>

#include <opencv2/core.hpp>

namespace teleop::vision {

/// Vertices (px) of a regular polygon, counter-clockwise in the image (y down), the
/// first at angle `rotation_rad` from +x.
std::vector<cv::Point2d> RegularPolygon(cv::Point2d centre_px, double circumradius_px, int edges,
                                        double rotation_rad = 0.0);

/// Area centroid of a simple polygon (shoelace), px.
cv::Point2d PolygonCentroid(const std::vector<cv::Point2d>& polygon_px);

/// Draws a marker into `image` (8-bit, 1 or 3 channels): the white `patch_px` polygon
/// (e.g. a projected circle) then the black `polygon_px` on it, with exact area
/// coverage (8x8 supersampling) so edges are anti-aliased and the area centroid is the
/// drawn one. Pixel centres are at integer coordinates (OpenCV's convention).
void DrawMarker(cv::Mat& image, const std::vector<cv::Point2d>& polygon_px,
                const std::vector<cv::Point2d>& patch_px, double black = 20.0, double white = 230.0);

}  // namespace teleop::vision
