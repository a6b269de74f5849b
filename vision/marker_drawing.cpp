#include "vision/marker_drawing.h"

#include <cmath>
#include <numbers>

#include <opencv2/imgproc.hpp>

namespace teleop::vision {
namespace {

constexpr int kSuper = 16;  // supersampling factor
constexpr int kShift = 8;  // fixed-point bits for fillPoly

std::vector<cv::Point> ToCanvas(const std::vector<cv::Point2d>& points, cv::Point origin) {
  std::vector<cv::Point> out;
  out.reserve(points.size());
  for (const cv::Point2d& p : points) {
    const double cx = (p.x + 0.5 - origin.x) * kSuper - 0.5, cy = (p.y + 0.5 - origin.y) * kSuper - 0.5;
    out.emplace_back(static_cast<int>(std::lround(cx * (1 << kShift))),
                     static_cast<int>(std::lround(cy * (1 << kShift))));
  }
  return out;
}

}  // namespace

std::vector<cv::Point2d> RegularPolygon(cv::Point2d centre_px, double circumradius_px, int edges,
                                        double rotation_rad) {
  std::vector<cv::Point2d> vertices;
  for (int i = 0; i < edges; ++i) {
    const double angle = rotation_rad + 2.0 * std::numbers::pi * i / edges;
    vertices.emplace_back(centre_px.x + circumradius_px * std::cos(angle),
                          centre_px.y + circumradius_px * std::sin(angle));
  }
  return vertices;
}

cv::Point2d PolygonCentroid(const std::vector<cv::Point2d>& polygon_px) {
  double area2 = 0, cx = 0, cy = 0;
  for (size_t i = 0; i < polygon_px.size(); ++i) {
    const cv::Point2d& a = polygon_px[i];
    const cv::Point2d& b = polygon_px[(i + 1) % polygon_px.size()];
    const double cross = a.x * b.y - b.x * a.y;
    area2 += cross;
    cx += (a.x + b.x) * cross;
    cy += (a.y + b.y) * cross;
  }
  return {cx / (3.0 * area2), cy / (3.0 * area2)};
}

void DrawMarker(cv::Mat& image, const std::vector<cv::Point2d>& polygon_px,
                const std::vector<cv::Point2d>& patch_px, double black, double white) {
  std::vector<cv::Point2f> all;
  for (const auto& p : patch_px) all.emplace_back(static_cast<float>(p.x), static_cast<float>(p.y));
  for (const auto& p : polygon_px) all.emplace_back(static_cast<float>(p.x), static_cast<float>(p.y));
  if (all.empty()) return;
  const cv::Rect box = (cv::boundingRect(all) + cv::Size(2, 2) - cv::Point(1, 1)) & cv::Rect(0, 0, image.cols, image.rows);
  if (box.empty()) return;
  cv::Mat canvas;
  cv::resize(image(box), canvas, {}, kSuper, kSuper, cv::INTER_NEAREST);
  const cv::Scalar white_colour = cv::Scalar::all(white), black_colour = cv::Scalar::all(black);
  if (!patch_px.empty()) {
    cv::fillPoly(canvas, std::vector<std::vector<cv::Point>>{ToCanvas(patch_px, box.tl())}, white_colour,
                 cv::LINE_8, kShift);
  }
  cv::fillPoly(canvas, std::vector<std::vector<cv::Point>>{ToCanvas(polygon_px, box.tl())}, black_colour,
               cv::LINE_8, kShift);
  cv::resize(canvas, image(box), box.size(), 0, 0, cv::INTER_AREA);
}

}  // namespace teleop::vision
