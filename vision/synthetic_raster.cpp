#include "vision/synthetic_raster.h"

#include <algorithm>
#include <cmath>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace teleop::vision {

std::vector<cv::Point2d> ProjectThrough(const SyntheticView& view,
                                        const std::vector<cv::Point3d>& points) {
  std::vector<cv::Point2d> out;
  if (points.empty()) return out;
  cv::projectPoints(points, view.rvec, view.tvec, view.K, view.D, out);
  return out;
}

namespace {

/// Adds the signed area of segment p0-p1 to an accumulation buffer (font-rs style):
/// after a running sum along each row, |sum| is the exact area coverage of every cell.
void AccumulateLine(cv::Point2d p0, cv::Point2d p1, cv::Mat& accumulation) {
  const int w = accumulation.cols - 2, h = accumulation.rows;
  if (p0.y == p1.y) return;
  double dir = 1.0;
  if (p0.y > p1.y) {
    std::swap(p0, p1);
    dir = -1.0;
  }
  const double dxdy = (p1.x - p0.x) / (p1.y - p0.y);
  double x = p0.x;
  if (p0.y < 0) x -= p0.y * dxdy;
  const int y_begin = std::max(0, static_cast<int>(std::floor(p0.y)));
  const int y_end = std::min(h, static_cast<int>(std::ceil(p1.y)));
  for (int y = y_begin; y < y_end; ++y) {
    float* a = accumulation.ptr<float>(y);
    const double dy = std::min(y + 1.0, p1.y) - std::max(static_cast<double>(y), p0.y);
    const double x_next = x + dxdy * dy;
    // Outside the buffer an edge acts as if on its border (exact for covered rows).
    const double xa = std::clamp(x, 0.0, static_cast<double>(w));
    const double xb = std::clamp(x_next, 0.0, static_cast<double>(w));
    const double d = dy * dir;
    const double x0 = std::min(xa, xb), x1 = std::max(xa, xb);
    const double x0_floor = std::floor(x0), x1_ceil = std::ceil(x1);
    const int x0i = static_cast<int>(x0_floor), x1i = static_cast<int>(x1_ceil);
    if (x1i <= x0i + 1) {
      const double xmf = 0.5 * (xa + xb) - x0_floor;
      a[x0i] += static_cast<float>(d - d * xmf);
      a[x0i + 1] += static_cast<float>(d * xmf);
    } else {
      const double s = 1.0 / (x1 - x0), x0f = x0 - x0_floor, x1f = x1 - x1_ceil + 1.0;
      const double a0 = 0.5 * s * (1 - x0f) * (1 - x0f), am = 0.5 * s * x1f * x1f;
      a[x0i] += static_cast<float>(d * a0);
      if (x1i == x0i + 2) {
        a[x0i + 1] += static_cast<float>(d * (1 - a0 - am));
      } else {
        const double a1 = s * (1.5 - x0f);
        a[x0i + 1] += static_cast<float>(d * (a1 - a0));
        for (int xi = x0i + 2; xi < x1i - 1; ++xi) a[xi] += static_cast<float>(d * s);
        const double a2 = a1 + (x1i - x0i - 3) * s;
        a[x1i - 1] += static_cast<float>(d * (1 - a2 - am));
      }
      a[x1i] += static_cast<float>(d * am);
    }
    x = x_next;
  }
}

}  // namespace

void PaintCoverage(cv::Mat& image, cv::Rect roi, const std::vector<RasterLayer>& layers) {
  roi &= cv::Rect(0, 0, image.cols, image.rows);
  if (roi.empty()) return;
  cv::Mat accumulation(roi.height, roi.width + 2, CV_32F);
  for (const RasterLayer& layer : layers) {
    accumulation.setTo(0);
    for (const auto& polygon : layer.polygons) {
      for (size_t i = 0; i < polygon.size(); ++i) {
        const cv::Point2d& p = polygon[i];
        const cv::Point2d& q = polygon[(i + 1) % polygon.size()];
        // Pixel centres are at integers: pixel u covers [u - 0.5, u + 0.5).
        AccumulateLine({p.x - roi.x + 0.5, p.y - roi.y + 0.5}, {q.x - roi.x + 0.5, q.y - roi.y + 0.5},
                       accumulation);
      }
    }
    const float value = static_cast<float>(layer.value);
    for (int y = 0; y < roi.height; ++y) {
      const float* a = accumulation.ptr<float>(y);
      uchar* row = image.ptr<uchar>(roi.y + y) + roi.x;
      float sum = 0;
      for (int x = 0; x < roi.width; ++x) {
        sum += a[x];
        const float c = std::min(1.0f, std::abs(sum));
        if (c > 0) row[x] = cv::saturate_cast<uchar>(row[x] + c * (value - row[x]));
      }
    }
  }
}

void BlurRegion(cv::Mat& image, cv::Rect roi, double sigma) {
  roi &= cv::Rect(0, 0, image.cols, image.rows);
  if (roi.empty() || sigma <= 0) return;
  const int pad = static_cast<int>(std::ceil(3 * sigma)) + 1;
  const cv::Rect outer = (roi + cv::Size(2 * pad, 2 * pad) - cv::Point(pad, pad)) &
                         cv::Rect(0, 0, image.cols, image.rows);
  cv::Mat blurred;
  cv::GaussianBlur(image(outer), blurred, cv::Size(0, 0), sigma, sigma, cv::BORDER_REPLICATE);
  blurred(roi - outer.tl()).copyTo(image(roi));
}

cv::Rect BoundsOf(const std::vector<cv::Point2d>& points, int margin, cv::Size size) {
  if (points.empty()) return {};
  double x0 = 1e18, y0 = 1e18, x1 = -1e18, y1 = -1e18;
  for (const cv::Point2d& p : points) {
    x0 = std::min(x0, p.x);
    y0 = std::min(y0, p.y);
    x1 = std::max(x1, p.x);
    y1 = std::max(y1, p.y);
  }
  const cv::Rect box(static_cast<int>(std::floor(x0)) - margin, static_cast<int>(std::floor(y0)) - margin,
                     static_cast<int>(std::ceil(x1 - x0)) + 2 * margin + 2,
                     static_cast<int>(std::ceil(y1 - y0)) + 2 * margin + 2);
  if (x1 < -1e6 || x0 > 1e6 || y1 < -1e6 || y0 > 1e6) return {};
  return box & cv::Rect(0, 0, size.width, size.height);
}

double Lighting(cv::Point2d pixel, cv::Size size) {
  return 0.70 + 0.38 * pixel.x / size.width - 0.12 * pixel.y / size.height;
}

}  // namespace teleop::vision
