#include "server/app/camera_info.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <vector>

namespace teleop::server::app {
namespace {

vision::StereoCalibration Rig() {
  vision::StereoCalibration c;
  c.image_size = cv::Size(1280, 720);
  c.M1 = (cv::Mat_<double>(3, 3) << 800, 0, 639.5, 0, 810, 359.5, 0, 0, 1);
  c.D1 = (cv::Mat_<double>(1, 4) << 0.1, -0.2, 0.001, 0.002);
  c.R1 = cv::Mat::eye(3, 3, CV_64F);
  c.P1 = (cv::Mat_<double>(3, 4) << 790, 0, 640, 0, 0, 790, 360, 0, 0, 0, 1, 0);
  c.M2 = (cv::Mat_<double>(3, 3) << 805, 0, 641, 0, 805, 361, 0, 0, 1);
  c.D2 = (cv::Mat_<double>(1, 8) << 0.1, -0.2, 0, 0, 0.01, 0.02, 0.03, 0.04);
  c.R2 = (cv::Mat_<double>(3, 3) << 0, -1, 0, 1, 0, 0, 0, 0, 1);
  c.P2 = (cv::Mat_<double>(3, 4) << 790, 0, 640, -47.4, 0, 790, 360, 0, 0, 0, 1, 0);
  return c;
}

void ExpectNear(const nlohmann::json& got, const std::vector<double>& want) {
  ASSERT_EQ(got.size(), want.size());
  for (size_t i = 0; i < want.size(); ++i) EXPECT_NEAR(got[i].get<double>(), want[i], 1e-12) << i;
}

TEST(CameraInfo, FullSizeIsTheCalibrationAsItIs) {
  const nlohmann::json info = CameraInfoMsg(Rig(), "left", 1.0, 1'700'000'000'123'456'789);
  EXPECT_EQ(info["header"]["stamp"]["sec"], 1'700'000'000);
  EXPECT_EQ(info["header"]["stamp"]["nanosec"], 123'456'789);
  EXPECT_EQ(info["header"]["frame_id"], "camera_left_optical_frame");
  EXPECT_EQ(info["width"], 1280);
  EXPECT_EQ(info["height"], 720);
  EXPECT_EQ(info["distortion_model"], "plumb_bob");
  ExpectNear(info["d"], {0.1, -0.2, 0.001, 0.002, 0.0});  // padded to plumb_bob's five
  ExpectNear(info["k"], {800, 0, 639.5, 0, 810, 359.5, 0, 0, 1});
  ExpectNear(info["r"], {1, 0, 0, 0, 1, 0, 0, 0, 1});
  ExpectNear(info["p"], {790, 0, 640, 0, 0, 790, 360, 0, 0, 0, 1, 0});
  EXPECT_EQ(info["binning_x"], 0);
  EXPECT_EQ(info["roi"]["width"], 0);
  EXPECT_EQ(info["roi"]["do_rectify"], false);
}

TEST(CameraInfo, HalfSizeScalesFocalLengthsAndShiftsThePrincipalPointByPixelCentres) {
  const nlohmann::json left = CameraInfoMsg(Rig(), "left", 0.5, 0);
  EXPECT_EQ(left["width"], 640);
  EXPECT_EQ(left["height"], 360);
  // c' = (c + 0.5) / 2 - 0.5: 639.5 -> 319.5, 359.5 -> 179.5, 640 -> 319.75, 360 -> 179.75.
  ExpectNear(left["k"], {400, 0, 319.5, 0, 405, 179.5, 0, 0, 1});
  ExpectNear(left["p"], {395, 0, 319.75, 0, 0, 395, 179.75, 0, 0, 0, 1, 0});
  const nlohmann::json right = CameraInfoMsg(Rig(), "right", 0.5, 0);
  EXPECT_EQ(right["header"]["frame_id"], "camera_right_optical_frame");
  EXPECT_EQ(right["distortion_model"], "rational_polynomial");
  ExpectNear(right["d"], {0.1, -0.2, 0, 0, 0.01, 0.02, 0.03, 0.04});
  ExpectNear(right["k"], {402.5, 0, 320.25, 0, 402.5, 180.25, 0, 0, 1});
  ExpectNear(right["r"], {0, -1, 0, 1, 0, 0, 0, 0, 1});
  // Tx = -fx' * baseline: -395 * 0.06 = -23.7.
  ExpectNear(right["p"], {395, 0, 319.75, -23.7, 0, 395, 179.75, 0, 0, 0, 1, 0});
}

TEST(CameraInfo, RefusesAnotherCameraAndABadScale) {
  EXPECT_THROW(CameraInfoMsg(Rig(), "middle", 1.0, 0), std::invalid_argument);
  EXPECT_THROW(CameraInfoMsg(Rig(), "left", 0.0, 0), std::invalid_argument);
  EXPECT_THROW(CameraInfoMsg(Rig(), "left", -1.0, 0), std::invalid_argument);
}

}  // namespace
}  // namespace teleop::server::app
