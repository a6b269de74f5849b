#include "vision/synthetic_board.h"

#include <cmath>

#include <opencv2/calib3d.hpp>

#include "vision/synthetic_rig.h"

namespace teleop::vision {

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;
constexpr int kEdgeSteps = 6;  // sub-segments per square edge, so distortion bends edges

cv::Point3d ToCamera(const SyntheticBoardPose& pose, double x, double y) {
  const cv::Vec3d p = pose.rotation * cv::Vec3d(x, y, 0) + pose.translation;
  return {p[0], p[1], p[2]};
}

/// A board-frame rectangle as a densely sampled outline in the camera frame.
std::vector<cv::Point3d> Rectangle(const SyntheticBoardPose& pose, double x0, double y0, double x1, double y1) {
  const double xs[4] = {x0, x1, x1, x0}, ys[4] = {y0, y0, y1, y1};
  std::vector<cv::Point3d> out;
  out.reserve(4 * kEdgeSteps);
  for (int e = 0; e < 4; ++e) {
    const int n = (e + 1) % 4;
    for (int k = 0; k < kEdgeSteps; ++k) {
      const double u = static_cast<double>(k) / kEdgeSteps;
      out.push_back(ToCamera(pose, xs[e] + u * (xs[n] - xs[e]), ys[e] + u * (ys[n] - ys[e])));
    }
  }
  return out;
}

cv::Matx33d EulerRotation(double rx, double ry, double rz) {
  cv::Mat r;
  cv::Mat ax = (cv::Mat_<double>(3, 1) << rx, 0, 0), ay = (cv::Mat_<double>(3, 1) << 0, ry, 0),
          az = (cv::Mat_<double>(3, 1) << 0, 0, rz);
  cv::Mat mx, my, mz;
  cv::Rodrigues(ax, mx);
  cv::Rodrigues(ay, my);
  cv::Rodrigues(az, mz);
  r = mz * my * mx;
  return cv::Matx33d(r);
}

bool InsideBoth(const std::vector<SyntheticView>& views, const SyntheticBoardPose& pose,
                const BoardGeometry& board) {
  std::vector<cv::Point3d> outline;
  for (const cv::Point3d& p : BoardOutline(board)) {
    const cv::Vec3d q = pose.rotation * cv::Vec3d(p.x, p.y, p.z) + pose.translation;
    if (q[2] < 0.2) return false;
    outline.emplace_back(q[0], q[1], q[2]);
  }
  for (const SyntheticView& view : views) {
    for (const cv::Point2d& px : ProjectThrough(view, outline)) {
      if (px.x < 6 || px.y < 6 || px.x > view.size.width - 7 || px.y > view.size.height - 7) return false;
    }
  }
  return true;
}

}  // namespace

std::vector<cv::Point3d> BoardOutline(const BoardGeometry& board) {
  const double m = (1.0 + board.margin_squares) * board.square_m;
  const double x1 = board.cols * board.square_m + m - board.square_m, y1 = board.rows * board.square_m + m - board.square_m;
  return {{-m, -m, 0}, {x1, -m, 0}, {x1, y1, 0}, {-m, y1, 0}};
}

void DrawBoard(cv::Mat& image, const SyntheticView& view, const SyntheticBoardPose& pose,
               const BoardGeometry& board, double blur_sigma) {
  const std::vector<cv::Point3d> corners = BoardOutline(board);
  const std::vector<cv::Point2d> outline =
      ProjectThrough(view, Rectangle(pose, corners[0].x, corners[0].y, corners[2].x, corners[2].y));
  const cv::Rect roi = BoundsOf(outline, 2, image.size());
  if (roi.empty()) return;
  const double light = Lighting((cv::Point2d(roi.tl()) + cv::Point2d(roi.br())) * 0.5, image.size());
  RasterLayer white{{outline}, std::min(250.0, 238.0 * light)};
  RasterLayer black{{}, 24.0 * light};
  const double s = board.square_m;
  for (int iy = 0; iy <= board.rows; ++iy) {
    for (int ix = 0; ix <= board.cols; ++ix) {
      if ((ix + iy) % 2 != 0) continue;
      const double x0 = (ix - 1) * s, y0 = (iy - 1) * s;
      black.polygons.push_back(ProjectThrough(view, Rectangle(pose, x0, y0, x0 + s, y0 + s)));
    }
  }
  PaintCoverage(image, roi, {white, black});
  BlurRegion(image, roi, blur_sigma);
}

std::vector<SyntheticBoardPose> SyntheticBoardPoses(cv::Size image_size) {
  const StereoCalibration rig = SyntheticRigCalibration(image_size);
  std::vector<SyntheticView> views(2);
  views[0] = {rig.M1, rig.D1, cv::Mat::zeros(3, 1, CV_64F), cv::Mat::zeros(3, 1, CV_64F), image_size};
  cv::Mat rvec;
  cv::Rodrigues(rig.R, rvec);
  views[1] = {rig.M2, rig.D2, rvec, rig.T, image_size};
  const BoardGeometry board;
  const cv::Vec3d board_centre(board.cols * board.square_m / 2 - board.square_m / 2,
                               board.rows * board.square_m / 2 - board.square_m / 2, 0);
  cv::RNG rng(20261213);
  std::vector<SyntheticBoardPose> poses;
  const double fx = rig.M1.at<double>(0, 0), cx = rig.M1.at<double>(0, 2), cy = rig.M1.at<double>(1, 2);
  for (int k = 0; k < 20; ++k) {
    const double base_z = 0.42 + 0.38 * ((k * 7) % 20) / 19.0;
    const double sign_x = (k % 2 == 0) ? 1 : -1, sign_y = ((k / 2) % 2 == 0) ? 1 : -1;
    for (int attempt = 0;; ++attempt) {
      const double shrink = attempt < 200 ? 1.0 : 0.5;  // fall back to gentler poses
      const double z = std::min(0.8, base_z + rng.uniform(0.0, 0.04) + (attempt >= 200 ? 0.1 : 0.0));
      const double rx = sign_x * rng.uniform(8.0, 35.0) * shrink * kDeg;
      const double ry = sign_y * rng.uniform(8.0, 35.0) * shrink * kDeg;
      const double rz = rng.uniform(-15.0, 15.0) * kDeg;
      const double u = rng.uniform(0.1, 0.9) * image_size.width, v = rng.uniform(0.1, 0.9) * image_size.height;
      const cv::Vec3d centre((u - cx) / fx * z, (v - cy) / fx * z, z);
      SyntheticBoardPose pose{EulerRotation(rx, ry, rz), {}};
      pose.translation = centre - pose.rotation * board_centre;
      if (InsideBoth(views, pose, board) || attempt > 2000) {
        poses.push_back(pose);
        break;
      }
    }
  }
  return poses;
}

}  // namespace teleop::vision
