#include "vision/synthetic_rig.h"

#include <stdexcept>
#include <string>

#include <opencv2/calib3d.hpp>

namespace teleop::vision {

namespace {

cv::Mat Intrinsics(double f_x, double f_y, double c_x, double c_y) {
  return (cv::Mat_<double>(3, 3) << f_x, 0, c_x, 0, f_y, c_y, 0, 0, 1);
}

cv::Mat Skew(const cv::Mat& t) {
  const double x = t.at<double>(0), y = t.at<double>(1), z = t.at<double>(2);
  return (cv::Mat_<double>(3, 3) << 0, -z, y, z, 0, -x, -y, x, 0);
}

}  // namespace

StereoCalibration SyntheticRigCalibration(cv::Size image_size) {
  if (image_size.width < 160 || image_size.height < 120 || image_size.width > 7680 ||
      image_size.height > 4320) {
    throw std::invalid_argument("synthetic image size must be between 160x120 and 7680x4320, got " +
                                std::to_string(image_size.width) + "x" +
                                std::to_string(image_size.height));
  }
  const double s = image_size.width / static_cast<double>(kSyntheticWidth);
  const double half_w = image_size.width / 2.0, half_h = image_size.height / 2.0;
  StereoCalibration c;
  c.image_size = image_size;
  c.M1 = Intrinsics(1000.0 * s, 1001.5 * s, half_w + 6.3 * s, half_h - 4.1 * s);
  c.D1 = (cv::Mat_<double>(1, 5) << -0.12, 0.05, 0.0008, -0.0005, 0.0);
  c.M2 = Intrinsics(995.0 * s, 996.2 * s, half_w - 3.8 * s, half_h + 2.7 * s);
  c.D2 = (cv::Mat_<double>(1, 5) << -0.115, 0.046, -0.0006, 0.0004, 0.0);
  // right_from_left: a slight toe-in about y plus small tilts; right camera at x = +0.12 m.
  const cv::Mat rvec = (cv::Mat_<double>(3, 1) << 0.0035, -0.012, 0.002);
  cv::Rodrigues(rvec, c.R);
  const cv::Mat right_centre_in_left = (cv::Mat_<double>(3, 1) << 0.12, 0.0008, -0.0012);
  c.T = -c.R * right_centre_in_left;
  c.E = Skew(c.T) * c.R;
  c.F = c.M2.inv().t() * c.E * c.M1.inv();
  c.F /= c.F.at<double>(2, 2);
  cv::stereoRectify(c.M1, c.D1, c.M2, c.D2, image_size, c.R, c.T, c.R1, c.R2, c.P1, c.P2, c.Q,
                    cv::CALIB_ZERO_DISPARITY, 0.0);
  c.rms = 0.0;
  c.epipolar_error = 0.0;
  c.pairs_used = 0;
  c.board_cols = 9;
  c.board_rows = 6;
  c.square_size = 0.025;
  return c;
}

cv::Size ParseImageSize(const std::string& text) {
  const auto x = text.find('x');
  const std::string bad = "bad image size '" + text + "': expected WxH, e.g. 1280x720";
  if (x == std::string::npos || x == 0 || x + 1 >= text.size()) throw std::invalid_argument(bad);
  const std::string w = text.substr(0, x), h = text.substr(x + 1);
  for (const std::string& part : {w, h}) {
    if (part.size() > 5 || part.find_first_not_of("0123456789") != std::string::npos) {
      throw std::invalid_argument(bad);
    }
  }
  return {std::stoi(w), std::stoi(h)};
}

}  // namespace teleop::vision
