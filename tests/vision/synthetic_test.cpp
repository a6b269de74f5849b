#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "tests/support/stereo_projection.h"
#include "vision/marker_sheet.h"
#include "vision/synthetic_board.h"
#include "vision/synthetic_rig.h"
#include "vision/synthetic_source.h"
#include "vision/synthetic_world.h"

namespace teleop::vision {
namespace {

using teleop::vision::testing::Project;

double Distance(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                   (a[2] - b[2]) * (a[2] - b[2]));
}

Eigen::Vector3d InPalm(const std::array<double, 3>& p) {
  return SyntheticPalmFromCamera() * Eigen::Vector3d(p[0], p[1], p[2]);
}

TEST(SyntheticRig, CalibrationIsConsistent) {
  const StereoCalibration c = SyntheticRigCalibration();
  EXPECT_EQ(c.image_size, cv::Size(1280, 720));
  EXPECT_NEAR(c.BaselineM(), 0.12, 0.002);
  EXPECT_NEAR(c.M1.at<double>(0, 0), 1000.0, 1e-9);
  EXPECT_NEAR(c.D1.at<double>(0), -0.12, 1e-12);
  EXPECT_EQ(c.board_cols, 9);
  EXPECT_EQ(c.board_rows, 6);
  EXPECT_EQ(c.pairs_used, 0);
  // A 3D point projects to an undistorted pair that satisfies x2^T F x1 = 0.
  for (const std::array<double, 3>& p :
       {std::array<double, 3>{0.05, -0.02, 0.5}, {-0.1, 0.08, 0.7}}) {
    std::vector<cv::Point2d> l{Project(c, 0, p)}, r{Project(c, 1, p)}, lu, ru;
    cv::undistortPoints(l, lu, c.M1, c.D1, cv::noArray(), c.M1);
    cv::undistortPoints(r, ru, c.M2, c.D2, cv::noArray(), c.M2);
    const cv::Mat x1 = (cv::Mat_<double>(3, 1) << lu[0].x, lu[0].y, 1);
    const cv::Mat x2 = (cv::Mat_<double>(3, 1) << ru[0].x, ru[0].y, 1);
    cv::Mat line = c.F * x1;
    const double residual_px = x2.dot(line) / std::hypot(line.at<double>(0), line.at<double>(1));
    EXPECT_LT(std::abs(residual_px), 1e-3);
  }
  ASSERT_EQ(c.Q.rows, 4);
}

TEST(SyntheticRig, OtherSizesScaleTheIntrinsics) {
  const StereoCalibration c = SyntheticRigCalibration({640, 480});
  EXPECT_NEAR(c.M1.at<double>(0, 0), 500.0, 1e-9);
  EXPECT_NEAR(c.M1.at<double>(0, 2), 320.0, 5.0);
  EXPECT_NEAR(c.M1.at<double>(1, 2), 240.0, 5.0);
  EXPECT_THROW(SyntheticRigCalibration({10, 10}), std::invalid_argument);
  EXPECT_EQ(ParseImageSize("640x480"), cv::Size(640, 480));
  EXPECT_THROW(ParseImageSize("640"), std::invalid_argument);
  EXPECT_THROW(ParseImageSize("x480"), std::invalid_argument);
  EXPECT_THROW(ParseImageSize("64ax480"), std::invalid_argument);
}

// palm-shift is idle with the whole hand moved: still for 1.5 s, 40 mm along +y of H (the
// camera's -x, SyntheticPalmFromCamera) in 0.6 s, held 1 s, back in 0.6 s.
TEST(SyntheticWorld, PalmShiftMovesEveryFingertipTogether) {
  EXPECT_EQ(SyntheticScenarioFrames("palm-shift"), 126);
  for (const auto& [frame, shift_m] :
       {std::pair{10, 0.0}, std::pair{70, 0.040}, std::pair{90, 0.040}, std::pair{120, 0.0}}) {
    const SyntheticScene moved = SyntheticSceneAt("palm-shift", frame);
    const SyntheticScene idle = SyntheticSceneAt("idle", frame);
    ASSERT_EQ(moved.markers.size(), 4u);
    for (size_t i = 0; i < moved.markers.size(); ++i) {
      const cv::Vec3d d = moved.markers[i].center_m - idle.markers[i].center_m;
      EXPECT_NEAR(d[0], -shift_m, 1e-12) << moved.markers[i].finger << " frame " << frame;
      EXPECT_NEAR(d[1], 0.0, 1e-12);
      EXPECT_NEAR(d[2], 0.0, 1e-12);
    }
  }
  const SyntheticScene midway = SyntheticSceneAt("palm-shift", 54);
  const double d =
      SyntheticSceneAt("idle", 54).markers[0].center_m[0] - midway.markers[0].center_m[0];
  EXPECT_GT(d, 0.005);
  EXPECT_LT(d, 0.035);
}

TEST(SyntheticSource, FramesAreDeterministic) {
  SyntheticSource a("demo", false), b("demo", false);
  StereoFrame f1, f2, f3;
  a.Render(200, f1);
  b.Render(200, f2);
  a.Render(201, f3);
  EXPECT_EQ(cv::norm(f1.left, f2.left, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(f1.right, f2.right, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(f1.left, f3.left, cv::NORM_L1), 0.0);
  EXPECT_EQ(f1.left.type(), CV_8UC1);
  EXPECT_EQ(f1.left.size(), cv::Size(1280, 720));
  ASSERT_TRUE(f1.truth.has_value());
  EXPECT_EQ(f1.truth->size(), 4u);
  EXPECT_EQ(f1.stamp_ns, static_cast<int64_t>(std::llround(200 * 1e9 / 30)));
}

TEST(SyntheticSource, TruthProjectsOntoTheMarkers) {
  SyntheticSource source("demo", false);
  const StereoCalibration c = *source.known_calibration();
  for (int64_t index : {0, 100, 140, 300, 330}) {
    StereoFrame frame;
    source.Render(index, frame);
    for (const auto& [finger, p] : *frame.truth) {
      for (int camera = 0; camera < 2; ++camera) {
        const cv::Mat& image = camera == 0 ? frame.left : frame.right;
        const cv::Point2d px = Project(c, camera, p);
        const cv::Point at(static_cast<int>(std::lround(px.x)),
                           static_cast<int>(std::lround(px.y)));
        ASSERT_TRUE(cv::Rect(0, 0, image.cols, image.rows).contains(at));
        EXPECT_LT(image.at<uchar>(at), 70) << finger << " frame " << index << " camera " << camera;
        // The white patch: bright pixels within ~11 mm (22 px) of the centre.
        double brightest = 0;
        cv::minMaxLoc(image(cv::Rect(at - cv::Point(20, 20), cv::Size(41, 41))), nullptr,
                      &brightest);
        EXPECT_GT(brightest, 170) << finger;
      }
    }
  }
}

TEST(SyntheticRenderer, MarkerCentroidIsTheProjectedDiscCentre) {
  SyntheticRenderOptions options;
  options.noise_sigma = 0;
  SyntheticSource source("idle", false, {1280, 720}, options);
  const StereoCalibration c = *source.known_calibration();
  StereoFrame frame;
  source.Render(10, frame);
  for (const auto& [finger, p] : *frame.truth) {
    for (int camera = 0; camera < 2; ++camera) {
      const cv::Mat& image = camera == 0 ? frame.left : frame.right;
      const cv::Point2d px = Project(c, camera, p);
      // Darkness-weighted centroid inside the white patch (radius ~ 9 mm ~ 17 px).
      double sum = 0, sx = 0, sy = 0;
      for (int v = int(px.y) - 20; v <= int(px.y) + 20; ++v) {
        for (int u = int(px.x) - 20; u <= int(px.x) + 20; ++u) {
          if (std::hypot(u - px.x, v - px.y) > 17) continue;
          const double w = std::max(0.0, 200.0 - image.at<uchar>(v, u));
          sum += w;
          sx += w * u;
          sy += w * v;
        }
      }
      EXPECT_LT(std::hypot(sx / sum - px.x, sy / sum - px.y), 0.06)
          << finger << " camera " << camera;
    }
  }
}

TEST(SyntheticScenario, ButtonPressMovesTheIndexAlongMinusPalmZ) {
  SyntheticSource source("button-press", false);
  StereoFrame rest, pressed;
  source.Render(0, rest);
  source.Render(45 + 22, pressed);  // middle of the first press
  const Eigen::Vector3d delta =
      InPalm(pressed.truth->at("index")) - InPalm(rest.truth->at("index"));
  EXPECT_LT(delta.z(), -0.022);
  EXPECT_LT(std::abs(delta.y()), 0.002);
  for (const char* other : {"thumb", "middle", "ring"}) {
    EXPECT_LT(Distance(pressed.truth->at(other), rest.truth->at(other)), 0.0015) << other;
  }
  StereoFrame still;
  source.Render(44, still);
  EXPECT_LT(Distance(still.truth->at("index"), rest.truth->at("index")), 0.0015);
}

TEST(SyntheticScenario, PinchBringsThumbAndIndexTogether) {
  SyntheticSource source("pinch", false);
  double min_distance = 1, start_distance = 0;
  for (int64_t i = 0; i < source.frames(); ++i) {
    const SyntheticScene scene = SyntheticSceneAt("pinch", i);
    const auto& t = scene.markers[0].center_m;
    const auto& x = scene.markers[1].center_m;
    ASSERT_EQ(scene.markers[0].finger, "thumb");
    const double d = cv::norm(t - x);
    if (i == 0) start_distance = d;
    min_distance = std::min(min_distance, d);
  }
  EXPECT_GT(start_distance, 0.06);
  EXPECT_NEAR(min_distance, kPinchClosedDistanceM, 0.0015);
}

TEST(SyntheticScenario, IdleTremorIsSmallButPresent) {
  const std::array<double, 3> zero{};
  double max_move = 0;
  const SyntheticScene first = SyntheticSceneAt("idle", 0);
  for (int64_t i = 1; i < SyntheticScenarioFrames("idle"); ++i) {
    const SyntheticScene scene = SyntheticSceneAt("idle", i);
    for (size_t k = 0; k < scene.markers.size(); ++k) {
      max_move =
          std::max(max_move, cv::norm(scene.markers[k].center_m - first.markers[k].center_m));
    }
  }
  (void)zero;
  EXPECT_GT(max_move, 0.0001);
  EXPECT_LT(max_move, 0.0015);
}

TEST(SyntheticScenario, LengthsStampsAndEnd) {
  SyntheticSource source("idle", false);
  StereoFrame frame;
  int64_t count = 0;
  while (source.Next(frame) == FrameStatus::kFrame) {
    EXPECT_EQ(frame.index, count);
    ++count;
  }
  EXPECT_EQ(count, 90);
  EXPECT_EQ(source.frame_count(), 90);
  EXPECT_EQ(source.Next(frame), FrameStatus::kEnd);
  EXPECT_EQ(SyntheticScenarioFrames("demo"), 390);
  EXPECT_EQ(source.Describe(), "synthetic:idle");
  EXPECT_DOUBLE_EQ(source.fps(), 30.0);
  SyntheticSource looping("idle", true, {320, 240});
  for (int i = 0; i < 95; ++i) ASSERT_EQ(looping.Next(frame), FrameStatus::kFrame);
  EXPECT_EQ(frame.index, 94);
  EXPECT_EQ(looping.frame_count(), -1);  // endless
  EXPECT_EQ(frame.left.size(), cv::Size(320, 240));
  EXPECT_EQ(looping.Describe(), "synthetic:idle@320x240");
}

TEST(SyntheticScenario, UnknownScenarioListsTheScenarios) {
  try {
    SyntheticSource source("jump", false);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("button-press"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("jump"), std::string::npos) << e.what();
  }
  EXPECT_THROW(SyntheticScenarioFrames(""), std::invalid_argument);
}

TEST(SyntheticCalibration, BoardsAreFoundAndCornersAreAccurate) {
  SyntheticSource source("calibration", false);
  const StereoCalibration c = *source.known_calibration();
  const std::vector<SyntheticBoardPose> poses = SyntheticBoardPoses(c.image_size);
  ASSERT_EQ(poses.size(), 20u);
  int found = 0;
  double worst_px = 0;
  for (int k = 0; k < 20; k += 2) {
    StereoFrame frame;
    source.Render(SyntheticBoardFrame(k), frame);
    EXPECT_TRUE(frame.truth.has_value() && frame.truth->empty());
    bool both = true;
    for (int camera = 0; camera < 2; ++camera) {
      const cv::Mat& image = camera == 0 ? frame.left : frame.right;
      std::vector<cv::Point2f> corners;
      if (!cv::findChessboardCorners(image, {9, 6}, corners,
                                     cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE)) {
        both = false;
        continue;
      }
      cv::cornerSubPix(image, corners, {5, 5}, {-1, -1},
                       {cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 40, 0.001});
      // Compare with the projected true corners (either ordering of the detection).
      std::vector<double> errors(2, 0.0);
      for (int i = 0; i < 54; ++i) {
        const cv::Vec3d p = poses[k].rotation * cv::Vec3d((i % 9) * 0.025, (i / 9) * 0.025, 0) +
                            poses[k].translation;
        const cv::Point2d truth = Project(c, camera, {p[0], p[1], p[2]});
        errors[0] = std::max(errors[0], cv::norm(cv::Point2d(corners[i]) - truth));
        errors[1] = std::max(errors[1], cv::norm(cv::Point2d(corners[53 - i]) - truth));
      }
      worst_px = std::max(worst_px, std::min(errors[0], errors[1]));
    }
    found += both;
  }
  EXPECT_GE(found, 9);
  EXPECT_LT(worst_px, 0.12);
}

TEST(SyntheticCalibration, HandScenariosHaveNoBoard) {
  EXPECT_FALSE(SyntheticSceneAt("demo", 5).board.has_value());
  EXPECT_EQ(SyntheticSceneAt("demo", 5).markers.size(), 4u);
  EXPECT_TRUE(SyntheticSceneAt("calibration", 5).board.has_value());
  EXPECT_TRUE(SyntheticSceneAt("calibration", 5).markers.empty());
}

TEST(SyntheticMarkerSheet, PngIsTrueScaleAndItsBoardIsFound) {
  const std::string path =
      (std::filesystem::temp_directory_path() / "teleop_marker_sheet_test.png").string();
  WriteMarkerSheet(path);
  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_GT(bytes.size(), 41u);
  EXPECT_EQ(bytes.substr(37, 4), "pHYs");  // right after the IHDR chunk
  const cv::Mat sheet = cv::imread(path, cv::IMREAD_GRAYSCALE);
  std::filesystem::remove(path);
  ASSERT_EQ(sheet.size(), cv::Size(3508, 2480));  // A4 landscape at 300 dpi
  cv::Mat small;
  cv::resize(sheet, small, {}, 0.25, 0.25, cv::INTER_AREA);
  std::vector<cv::Point2f> corners;
  ASSERT_TRUE(cv::findChessboardCorners(small, {9, 6}, corners));
  const double expected_px = 25.0 / 25.4 * 300.0 * 0.25;
  EXPECT_NEAR(cv::norm(corners[0] - corners[1]), expected_px, 0.5);
  EXPECT_NEAR(cv::norm(corners[0] - corners[9]), expected_px, 0.5);
}

TEST(SyntheticMarkerSheet, SvgHasTheBoardMarkersAndSizes) {
  const std::string svg = MarkerSheetSvg();
  EXPECT_NE(svg.find("width=\"297mm\" height=\"210mm\" viewBox=\"0 0 297 210\""),
            std::string::npos);
  size_t polygons = 0;
  for (size_t at = svg.find("<polygon"); at != std::string::npos; at = svg.find("<polygon", at + 1))
    ++polygons;
  EXPECT_EQ(polygons, 35u + 4u);  // half of the 10x7 squares, rounded up, and four markers
  for (const char* text :
       {"9x6 inner corners, 25 mm squares, 250 x 175 mm", "thumb: 3 edges", "index: 4 edges",
        "middle: 5 edges", "ring: 6 edges", "patch 22 mm", "100 mm"}) {
    EXPECT_NE(svg.find(text), std::string::npos) << text;
  }
  EXPECT_THROW(WriteMarkerSheet("/tmp/sheet.pdf"), std::invalid_argument);
  MarkerSheetOptions big;
  big.board.square_m = 0.04;
  EXPECT_THROW(MarkerSheetSvg(big), std::invalid_argument);
}

}  // namespace
}  // namespace teleop::vision
