#include "vision/calibration_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/calib3d.hpp>
#include <stdexcept>

namespace teleop::vision {

namespace {

constexpr double kDeg = 180.0 / CV_PI;
constexpr int kMinTurnedViews = 2;

std::string Format(const char* pattern, double value) {
  char text[64];
  std::snprintf(text, sizeof text, pattern, value);
  return text;
}

std::string JoinNames(const std::vector<std::string>& names) {
  std::string out;
  for (size_t i = 0; i < names.size(); ++i)
    out += (i == 0 ? "" : i + 1 == names.size() ? " and " : ", ") + names[i];
  return out;
}

/// Left-camera point at `depth_m` seen at distorted pixel `px`.
cv::Point3d BackProject(const StereoCalibration& c, cv::Point2d px, double depth_m) {
  std::vector<cv::Point2d> in{px}, normalized;
  cv::undistortPoints(in, normalized, c.M1, c.D1);
  return {normalized[0].x * depth_m, normalized[0].y * depth_m, depth_m};
}

/// Triangulates distorted pixels `l`, `r` through `c` (linear, normalized coordinates).
cv::Point3d Triangulate(const StereoCalibration& c, cv::Point2d l, cv::Point2d r) {
  std::vector<cv::Point2d> pl{l}, pr{r}, nl, nr;
  cv::undistortPoints(pl, nl, c.M1, c.D1);
  cv::undistortPoints(pr, nr, c.M2, c.D2);
  cv::Mat p1 = cv::Mat::eye(3, 4, CV_64F), p2(3, 4, CV_64F);
  c.R.copyTo(p2.colRange(0, 3));
  c.T.reshape(1, 3).copyTo(p2.col(3));
  cv::Mat h;
  cv::triangulatePoints(p1, p2, cv::Mat(nl).reshape(1, 2), cv::Mat(nr).reshape(1, 2), h);
  h.convertTo(h, CV_64F);
  const double w = h.at<double>(3, 0);
  return {h.at<double>(0, 0) / w, h.at<double>(1, 0) / w, h.at<double>(2, 0) / w};
}

/// Adds `delta` to intrinsic parameter `index` (std-dev order) of camera matrix `m`,
/// distortion `d`; false if the model does not have that coefficient.
bool Perturb(cv::Mat& m, cv::Mat& d, size_t index, double delta) {
  static const int kMatrixEntry[4][2] = {{0, 0}, {1, 1}, {0, 2}, {1, 2}};
  if (index < 4) {
    m.at<double>(kMatrixEntry[index][0], kMatrixEntry[index][1]) += delta;
    return true;
  }
  const size_t k = index - 4;  // std devs and distortion share the order k1 k2 p1 p2 k3 ...
  if (k >= d.total()) return false;
  d.at<double>(static_cast<int>(k)) += delta;
  return true;
}

}  // namespace

CameraReport DescribeCamera(const std::string& camera, const IntrinsicsFit& fit,
                            const std::vector<std::vector<cv::Point2f>>& views,
                            cv::Size image_size) {
  CameraReport report;
  report.camera = camera;
  report.fit = fit;
  for (const cv::Affine3d& pose : fit.camera_from_board) {
    const cv::Matx33d r = pose.rotation();
    const double nx = std::abs(r(0, 2)), ny = std::abs(r(1, 2)), nz = std::abs(r(2, 2));
    if (std::acos(std::min(1.0, nz)) * kDeg >= kTiltedViewDeg) ++report.views_tilted;
    if (std::atan2(nx, nz) * kDeg >= kTurnedViewDeg) ++report.views_turned_lr;
    if (std::atan2(ny, nz) * kDeg >= kTurnedViewDeg) ++report.views_turned_ud;
  }
  const double w = image_size.width, h = image_size.height;
  const char* names[4] = {"top-left", "top-right", "bottom-left", "bottom-right"};
  bool reached[4] = {false, false, false, false};
  for (const std::vector<cv::Point2f>& view : views) {
    for (const cv::Point2f& p : view) {
      const bool left = p.x<w / 3, right = p.x> 2 * w / 3, top = p.y<h / 3, bottom = p.y> 2 * h / 3;
      reached[0] |= top && left;
      reached[1] |= top && right;
      reached[2] |= bottom && left;
      reached[3] |= bottom && right;
    }
  }
  for (int i = 0; i < 4; ++i) {
    if (reached[i]) report.corners_reached.emplace_back(names[i]);
  }
  return report;
}

std::vector<std::string> CameraWarnings(const CameraReport& camera) {
  std::vector<std::string> warnings;
  const std::string who = camera.camera + " camera: ";
  const int views = static_cast<int>(camera.fit.camera_from_board.size());
  if (camera.views_tilted < kMinTiltedViews) {
    warnings.push_back(who + "focal length and principal point not constrained: only " +
                       std::to_string(camera.views_tilted) + " of " + std::to_string(views) +
                       " boards are tilted by " + Format("%.0f", kTiltedViewDeg) +
                       " deg or more (need " + std::to_string(kMinTiltedViews) +
                       "); add views with the board turned 20-40 deg left, right, up and down");
  }
  if (camera.views_turned_lr < kMinTurnedViews) {
    warnings.push_back(who + "fx and the principal point's x weakly constrained: " +
                       std::to_string(camera.views_turned_lr) +
                       " boards turned left or right; add views with the board turned 20-40 deg "
                       "about its vertical axis");
  }
  if (camera.views_turned_ud < kMinTurnedViews) {
    warnings.push_back(who + "fy and the principal point's y weakly constrained: " +
                       std::to_string(camera.views_turned_ud) +
                       " boards turned up or down; add views with the board turned 20-40 deg about "
                       "its horizontal axis");
  }
  std::vector<std::string> missing;
  for (const char* corner : {"top-left", "top-right", "bottom-left", "bottom-right"}) {
    if (std::find(camera.corners_reached.begin(), camera.corners_reached.end(), corner) ==
        camera.corners_reached.end())
      missing.emplace_back(corner);
  }
  if (!missing.empty()) {
    warnings.push_back(
        who + "principal point and distortion weakly constrained: the board never reached the " +
        JoinNames(missing) + " corner" + (missing.size() > 1 ? "s" : "") +
        " of the image; add views with the board in " +
        (missing.size() > 1 ? "those corners" : "it"));
  }
  const std::vector<double>& s = camera.fit.std_devs;
  const cv::Mat& m = camera.fit.camera_matrix;
  if (s.size() >= 4 && !m.empty()) {
    const double f_fraction = std::max(s[0] / m.at<double>(0, 0), s[1] / m.at<double>(1, 1));
    if (f_fraction > kMaxFocalStdFraction) {
      warnings.push_back(who + "focal length uncertain: std dev " +
                         Format("%.2f", 100.0 * f_fraction) +
                         " % of f; add tilted views (20-40 deg) at different distances");
    }
    const double c_std = std::max(s[2], s[3]);
    if (c_std > kMaxPrincipalStdPx) {
      warnings.push_back(who + "principal point uncertain: std dev " + Format("%.2f", c_std) +
                         " px; add tilted views with the board near each image corner");
    }
  }
  return warnings;
}

namespace {

/// A point of the 3x3 grid at the working distance and the pixels `calibration` sees it at.
struct GridPoint {
  cv::Point2d left_px, right_px;
};

/// The 3x3 grid of points in the middle half of the left image at `distance_m` that both
/// cameras of `calibration` see. Throws std::invalid_argument for a distance <= 0.
std::vector<GridPoint> GridPoints(const StereoCalibration& calibration, double distance_m) {
  if (!(distance_m > 0.0) || !std::isfinite(distance_m))
    throw std::invalid_argument("working distance must be positive, got " +
                                std::to_string(distance_m));
  const cv::Size size = calibration.image_size;
  const double cx = calibration.M1.at<double>(0, 2), cy = calibration.M1.at<double>(1, 2);
  cv::Mat rvec;
  cv::Rodrigues(calibration.R, rvec);
  std::vector<GridPoint> grid;
  for (int iy = -1; iy <= 1; ++iy) {
    for (int ix = -1; ix <= 1; ++ix) {
      const cv::Point2d left_px(cx + 0.25 * ix * size.width, cy + 0.25 * iy * size.height);
      const cv::Point3d p = BackProject(calibration, left_px, distance_m);
      std::vector<cv::Point2d> right_px;
      cv::projectPoints(std::vector<cv::Point3d>{p}, rvec, calibration.T, calibration.M2,
                        calibration.D2, right_px);
      const cv::Point2d r = right_px[0];
      if (r.x < 0 || r.y < 0 || r.x >= size.width || r.y >= size.height) continue;
      grid.push_back({left_px, r});
    }
  }
  return grid;
}

}  // namespace

double PredictedTriangulationErrorMm(const StereoCalibration& calibration,
                                     const std::vector<double>& left_std,
                                     const std::vector<double>& right_std, double distance_m) {
  const std::vector<GridPoint> grid = GridPoints(calibration, distance_m);
  double variance_sum = 0.0;
  for (const GridPoint& g : grid) {
    const cv::Point3d base = Triangulate(calibration, g.left_px, g.right_px);
    for (int camera = 0; camera < 2; ++camera) {
      const std::vector<double>& stds = camera == 0 ? left_std : right_std;
      for (size_t i = 0; i < stds.size(); ++i) {
        if (!(stds[i] > 0.0)) continue;
        StereoCalibration moved = calibration;
        cv::Mat& m = camera == 0 ? moved.M1 : moved.M2;
        cv::Mat& d = camera == 0 ? moved.D1 : moved.D2;
        m = m.clone();
        d = d.clone();
        if (!Perturb(m, d, i, stds[i])) continue;
        const cv::Point3d delta = Triangulate(moved, g.left_px, g.right_px) - base;
        variance_sum += delta.dot(delta);
      }
    }
  }
  return grid.empty() ? 0.0 : 1e3 * std::sqrt(variance_sum / static_cast<double>(grid.size()));
}

double JackknifeTriangulationErrorMm(const StereoCalibration& calibration,
                                     const std::vector<StereoCalibration>& without_group,
                                     double distance_m) {
  const std::vector<GridPoint> grid = GridPoints(calibration, distance_m);
  const double groups = static_cast<double>(without_group.size());
  if (without_group.size() < 2 || grid.empty()) return 0.0;
  double variance_sum = 0.0;
  for (const GridPoint& g : grid) {
    std::vector<cv::Point3d> points;
    cv::Point3d mean(0, 0, 0);
    for (const StereoCalibration& c : without_group) {
      points.push_back(Triangulate(c, g.left_px, g.right_px));
      mean += points.back() / groups;
    }
    double spread = 0.0;
    for (const cv::Point3d& p : points) spread += (p - mean).dot(p - mean);
    variance_sum += (groups - 1.0) / groups * spread;
  }
  return 1e3 * std::sqrt(variance_sum / static_cast<double>(grid.size()));
}

}  // namespace teleop::vision
