#pragma once

// Where a point lands in a calibrated rig's images: the vision tests' ground truth in pixels.

#include <array>
#include <opencv2/calib3d.hpp>
#include <vector>

#include "vision/stereo_calibration.h"

namespace teleop::vision::testing {

/// Where `p` (left camera frame, m) lands in image `camera` (0 left, 1 right) of `c`,
/// distorted pixels.
inline cv::Point2d Project(const StereoCalibration& c, int camera, const std::array<double, 3>& p) {
  cv::Mat rvec = cv::Mat::zeros(3, 1, CV_64F), tvec = cv::Mat::zeros(3, 1, CV_64F);
  if (camera == 1) {
    cv::Rodrigues(c.R, rvec);
    tvec = c.T;
  }
  std::vector<cv::Point2d> out;
  cv::projectPoints(std::vector<cv::Point3d>{{p[0], p[1], p[2]}}, rvec, tvec,
                    camera == 0 ? c.M1 : c.M2, camera == 0 ? c.D1 : c.D2, out);
  return out[0];
}

}  // namespace teleop::vision::testing
