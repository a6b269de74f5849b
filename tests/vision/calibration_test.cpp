#include <cmath>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "vision/calibration.h"

namespace teleop::vision {
namespace {

constexpr const char* kDocData = "/usr/share/doc/opencv-doc/examples/data";
const std::vector<std::string> kDocIds = {"01", "02", "03", "04", "05", "06", "07",
                                          "08", "09", "11", "12", "13", "14"};

// ---- Boards rendered by the test through known pinhole cameras (no distortion) ----

constexpr int kTexSquare = 32;  // texture px per square
constexpr double kSquare = 0.025;
const cv::Size kBoard(9, 6);
const cv::Size kImage(640, 480);
const cv::Matx33d kK(520, 0, 322, 0, 518, 238, 0, 0, 1);
const cv::Vec3d kRightFromLeftT(-0.07, 0.0, 0.0);

/// A white-margined chessboard texture of (cols+1) x (rows+1) squares.
cv::Mat BoardTexture() {
  const int w = (kBoard.width + 3) * kTexSquare, h = (kBoard.height + 3) * kTexSquare;
  cv::Mat tex(h, w, CV_8UC1, cv::Scalar(255));
  for (int r = 0; r <= kBoard.height; ++r)
    for (int c = 0; c <= kBoard.width; ++c)
      if ((r + c) % 2 == 0)
        tex(cv::Rect(kTexSquare * (c + 1), kTexSquare * (r + 1), kTexSquare, kTexSquare)).setTo(0);
  return tex;
}

/// Image of the board seen by camera `k` at pose camera_from_board.
cv::Mat RenderBoard(const cv::Affine3d& camera_from_board) {
  static const cv::Mat tex = BoardTexture();
  const double s = kTexSquare / kSquare, o = 2.0 * kTexSquare - 0.5;  // first inner corner in texture px
  const cv::Matx33d texture_from_board(s, 0, o, 0, s, o, 0, 0, 1);
  const cv::Matx33d r = camera_from_board.rotation();
  const cv::Vec3d t = camera_from_board.translation();
  const cv::Matx33d rt(r(0, 0), r(0, 1), t[0], r(1, 0), r(1, 1), t[1], r(2, 0), r(2, 1), t[2]);
  const cv::Matx33d image_from_texture = kK * rt * texture_from_board.inv();
  cv::Mat image;
  cv::warpPerspective(tex, image, cv::Mat(image_from_texture), kImage, cv::INTER_LINEAR, cv::BORDER_CONSTANT,
                      cv::Scalar(120));
  cv::GaussianBlur(image, image, cv::Size(5, 5), 0.8);
  return image;
}

/// Board pose: rotation `rvec`, board centre at `centre_m` in the left camera.
cv::Affine3d PoseAt(cv::Vec3d rvec, cv::Vec3d centre_m) {
  const cv::Affine3d rotation(rvec, cv::Vec3d(0, 0, 0));
  const cv::Vec3d centre_on_board(4 * kSquare, 2.5 * kSquare, 0);
  return cv::Affine3d(rotation.rotation(), centre_m - rotation.rotation() * centre_on_board);
}

std::vector<cv::Affine3d> SyntheticPoses() {
  return {PoseAt({0.0, 0.0, 0.0}, {0.03, 0.0, 0.40}),      PoseAt({0.35, 0.0, 0.0}, {0.0, -0.05, 0.42}),
          PoseAt({-0.35, 0.1, 0.0}, {0.05, 0.05, 0.45}),   PoseAt({0.0, 0.4, 0.1}, {-0.04, 0.0, 0.40}),
          PoseAt({0.1, -0.4, -0.1}, {0.08, -0.02, 0.42}),  PoseAt({0.25, 0.25, 0.3}, {-0.05, 0.06, 0.36}),
          PoseAt({-0.2, -0.3, 0.2}, {0.09, 0.07, 0.46}),   PoseAt({0.3, -0.2, -0.3}, {-0.02, -0.07, 0.38}),
          PoseAt({-0.3, 0.3, 0.5}, {0.0, 0.0, 0.33})};
}

cv::Affine3d RightFromLeft() { return cv::Affine3d(cv::Matx33d::eye(), kRightFromLeftT); }

// ---- Detection and collection on rendered boards ----

TEST(CalibrationDetect, FindsRenderedBoardAtSubPixelAccuracy) {
  const cv::Affine3d pose = SyntheticPoses()[1];
  const cv::Mat image = RenderBoard(pose);
  for (const bool fast : {false, true}) {
    const std::optional<BoardObservation> obs = DetectBoard(image, kBoard, fast);
    ASSERT_TRUE(obs.has_value());
    ASSERT_EQ(obs->corners.size(), 54u);
    EXPECT_EQ(obs->image_size, kImage);
    std::vector<cv::Point2f> truth;
    const std::vector<cv::Point3f> object = BoardPoints(kBoard, kSquare);
    cv::projectPoints(object, pose.rvec(), pose.translation(), kK, cv::noArray(), truth);
    // Either numbering of the board is allowed; compare against the nearer one.
    double forward = 0, backward = 0;
    for (size_t i = 0; i < truth.size(); ++i) {
      forward = std::max(forward, cv::norm(obs->corners[i] - truth[i]));
      backward = std::max(backward, cv::norm(obs->corners[i] - truth[truth.size() - 1 - i]));
    }
    EXPECT_LT(std::min(forward, backward), 0.15);
  }
  cv::Mat bgr;
  cv::cvtColor(image, bgr, cv::COLOR_GRAY2BGR);
  EXPECT_TRUE(DetectBoard(bgr, kBoard).has_value());
}

TEST(CalibrationDetect, NoBoardNoDetection) {
  const cv::Mat blank(kImage, CV_8UC1, cv::Scalar(128));
  EXPECT_FALSE(DetectBoard(blank, kBoard).has_value());
  EXPECT_FALSE(DetectBoard(blank, kBoard, true).has_value());
  EXPECT_FALSE(DetectBoard(cv::Mat(), kBoard).has_value());
  EXPECT_FALSE(DetectBoard(RenderBoard(SyntheticPoses()[0]), cv::Size(7, 7)).has_value());
  EXPECT_THROW(DetectBoard(blank, cv::Size(1, 6)), std::invalid_argument);
}

TEST(CalibrationDetect, BoardPointsAreRowMajorMetres) {
  const std::vector<cv::Point3f> p = BoardPoints(kBoard, kSquare);
  ASSERT_EQ(p.size(), 54u);
  EXPECT_FLOAT_EQ(p[1].x, 0.025f);
  EXPECT_FLOAT_EQ(p[9].y, 0.025f);
  EXPECT_FLOAT_EQ(p[53].x, 0.2f);
  EXPECT_FLOAT_EQ(p[53].z, 0.0f);
  EXPECT_THROW(BoardPoints(kBoard, 0.0), std::invalid_argument);
  EXPECT_THROW(StereoCalibrator(kBoard, -1.0), std::invalid_argument);
  EXPECT_THROW(StereoCalibrator(cv::Size(9, 1), 0.025), std::invalid_argument);
}

TEST(CalibrationCollect, SkippedPairsSayWhy) {
  StereoCalibrator calibrator(kBoard, kSquare);
  const cv::Mat board = RenderBoard(SyntheticPoses()[0]);
  const cv::Mat blank(kImage, CV_8UC1, cv::Scalar(128));
  EXPECT_EQ(calibrator.AddPair(cv::Mat(), board).status, PairStatus::kUnreadable);
  EXPECT_EQ(calibrator.AddPair(board, cv::Mat(320, 240, CV_8UC1, cv::Scalar(0))).status, PairStatus::kSizesDiffer);
  EXPECT_EQ(calibrator.AddPair(blank, board).status, PairStatus::kNotFoundLeft);
  EXPECT_EQ(calibrator.AddPair(board, blank).status, PairStatus::kNotFoundRight);
  const PairResult both = calibrator.AddPair(blank, blank);
  EXPECT_EQ(both.status, PairStatus::kNotFoundBoth);
  EXPECT_NE(both.reason.find("not found"), std::string::npos);
  EXPECT_TRUE(calibrator.pairs().empty());
  EXPECT_TRUE(calibrator.AddPair(board, board).added());
  cv::Mat big;
  cv::resize(board, big, cv::Size(800, 600));
  EXPECT_EQ(calibrator.AddPair(big, big).status, PairStatus::kSizeChanged);
  EXPECT_EQ(calibrator.pairs().size(), 1u);
}

TEST(CalibrationCollect, TooFewPairsIsAnError) {
  StereoCalibrator calibrator(kBoard, kSquare);
  const std::vector<cv::Affine3d> poses = SyntheticPoses();
  for (int i = 0; i + 1 < kMinCalibrationPairs; ++i)
    ASSERT_TRUE(calibrator.AddPair(RenderBoard(poses[i]), RenderBoard(RightFromLeft() * poses[i])).added());
  EXPECT_THROW(calibrator.Solve(), std::runtime_error);
  EXPECT_THROW(StereoCalibrator().Solve(), std::runtime_error);
}

TEST(CalibrationCollect, DegenerateRigFailsCleanly) {
  // Both cameras see the same images: no baseline, which Solve must refuse, not return.
  StereoCalibrator calibrator(kBoard, kSquare);
  for (const cv::Affine3d& pose : SyntheticPoses()) {
    const cv::Mat image = RenderBoard(pose);
    ASSERT_TRUE(calibrator.AddPair(image, image).added());
  }
  try {
    const StereoCalibration c = calibrator.Solve();
    ADD_FAILURE() << "solved a rig without baseline: |T| = " << c.BaselineM();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("stereo calibration failed"), std::string::npos) << e.what();
  }
}

TEST(CalibrationCollect, CoverageGrowsWithVariedBoards) {
  StereoCalibrator calibrator(kBoard, kSquare);
  EXPECT_EQ(calibrator.Coverage().x, 0.0);
  const std::vector<cv::Affine3d> poses = SyntheticPoses();
  ASSERT_TRUE(calibrator.AddPair(RenderBoard(poses[0]), RenderBoard(poses[0])).added());
  const CalibrationCoverage one = calibrator.Coverage();
  EXPECT_EQ(one.x, 0.0);
  EXPECT_EQ(one.y, 0.0);
  for (size_t i = 1; i < poses.size(); ++i) calibrator.AddPair(RenderBoard(poses[i]), RenderBoard(poses[i]));
  const CalibrationCoverage all = calibrator.Coverage();
  EXPECT_GT(all.x, 0.1);
  EXPECT_GT(all.y, 0.1);
  EXPECT_GT(all.size, one.size);
  EXPECT_GT(all.skew, 0.3);
  for (const double v : {all.x, all.y, all.size, all.skew}) EXPECT_LE(v, 1.0);
  EXPECT_FALSE(all.good_enough);
}

// ---- A full solve on rendered boards, against the known rig ----

class CalibrationSynthetic : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    calibrator_ = std::make_unique<StereoCalibrator>(kBoard, kSquare);
    for (const cv::Affine3d& pose : SyntheticPoses())
      calibrator_->AddPair(RenderBoard(pose), RenderBoard(RightFromLeft() * pose));
    calibration_ = std::make_unique<StereoCalibration>(calibrator_->Solve());
  }
  static void TearDownTestSuite() {
    calibrator_.reset();
    calibration_.reset();
  }
  static std::unique_ptr<StereoCalibrator> calibrator_;
  static std::unique_ptr<StereoCalibration> calibration_;
};
std::unique_ptr<StereoCalibrator> CalibrationSynthetic::calibrator_;
std::unique_ptr<StereoCalibration> CalibrationSynthetic::calibration_;

TEST_F(CalibrationSynthetic, RecoversTheRenderedRig) {
  const StereoCalibration& c = *calibration_;
  EXPECT_EQ(c.pairs_used, static_cast<int>(SyntheticPoses().size()));
  // Measured: RMS 0.043 px, epipolar 0.009 px, fx 519.9 (520), baseline 69.995 mm (70).
  EXPECT_LT(c.rms, 0.1);
  EXPECT_LT(c.epipolar_error, 0.03);
  EXPECT_NEAR(c.M1.at<double>(0, 0), kK(0, 0), 2.0);
  EXPECT_NEAR(c.M2.at<double>(1, 1), kK(1, 1), 2.0);
  EXPECT_NEAR(c.M1.at<double>(0, 2), kK(0, 2), 2.0);
  EXPECT_NEAR(c.BaselineM(), 0.07, 0.0003);
  EXPECT_LT(cv::norm(c.R, cv::Mat::eye(3, 3, CV_64F)), 0.003);
}

TEST_F(CalibrationSynthetic, BoardPoseMatchesTheRenderedPose) {
  const cv::Affine3d truth = PoseAt({0.2, -0.1, 0.3}, {0.01, 0.02, 0.41});
  const std::optional<BoardPose> pose = EstimateBoardPose(RenderBoard(truth), *calibration_);
  ASSERT_TRUE(pose.has_value());
  EXPECT_LT(pose->reprojection_rms_px, 0.2);
  // The board may be numbered from its far corner: then it is turned by pi about z.
  cv::Affine3d estimate = pose->camera_from_board;
  const cv::Vec3d far_corner(8 * kSquare, 5 * kSquare, 0);
  if (cv::norm(estimate.translation() - truth.translation()) > 0.05)
    estimate = estimate * cv::Affine3d(cv::Vec3d(0, 0, CV_PI), far_corner);
  EXPECT_LT(cv::norm(estimate.translation() - truth.translation()), 0.002);
  const cv::Affine3d delta = estimate.inv() * truth;
  EXPECT_LT(cv::norm(delta.rvec()), 0.01);
  EXPECT_FALSE(EstimateBoardPose(cv::Mat(kImage, CV_8UC1, cv::Scalar(128)), *calibration_).has_value());
  EXPECT_THROW(EstimateBoardPose(RenderBoard(truth), cv::Mat::eye(2, 2, CV_64F), cv::Mat(), kBoard, kSquare),
               std::invalid_argument);
}

// ---- OpenCV's own stereo pairs (Debian opencv-doc, installed by scripts/setup) ----

class CalibrationOpenCvDoc : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (!std::filesystem::is_directory(kDocData)) {
      setup_error_ = std::string(kDocData) + " is missing: install the opencv-doc package (scripts/setup)";
      return;
    }
    calibrator_ = std::make_unique<StereoCalibrator>(kBoard, kSquare);
    for (const std::string& id : kDocIds) {
      const std::string left = std::string(kDocData) + "/left" + id + ".jpg";
      const std::string right = std::string(kDocData) + "/right" + id + ".jpg";
      const PairResult result = calibrator_->AddPair(cv::imread(left), cv::imread(right));
      if (!result.added()) skipped_.push_back(id + ": " + result.reason);
    }
    calibration_ = std::make_unique<StereoCalibration>(calibrator_->Solve());
  }
  static void TearDownTestSuite() {
    calibrator_.reset();
    calibration_.reset();
  }
  void SetUp() override { ASSERT_TRUE(setup_error_.empty()) << setup_error_; }

  static std::string setup_error_;
  static std::vector<std::string> skipped_;
  static std::unique_ptr<StereoCalibrator> calibrator_;
  static std::unique_ptr<StereoCalibration> calibration_;
};
std::string CalibrationOpenCvDoc::setup_error_;
std::vector<std::string> CalibrationOpenCvDoc::skipped_;
std::unique_ptr<StereoCalibrator> CalibrationOpenCvDoc::calibrator_;
std::unique_ptr<StereoCalibration> CalibrationOpenCvDoc::calibration_;

TEST_F(CalibrationOpenCvDoc, UsesAllThirteenPairs) {
  EXPECT_TRUE(skipped_.empty()) << skipped_.front();
  EXPECT_EQ(calibration_->pairs_used, 13);
  EXPECT_EQ(calibration_->image_size, cv::Size(640, 480));
}

TEST_F(CalibrationOpenCvDoc, ErrorsAreSubPixel) {
  // Measured: RMS 0.195 px, mean epipolar error 0.103 px.
  EXPECT_LE(calibration_->rms, 0.5);
  EXPECT_LE(calibration_->epipolar_error, 0.2);
  EXPECT_GT(calibration_->epipolar_error, 0.0);
}

TEST_F(CalibrationOpenCvDoc, RigIsPlausible) {
  const StereoCalibration& c = *calibration_;
  // Measured 83.2 mm with 25 mm squares; the right camera sits along +x of the left.
  EXPECT_GT(c.BaselineM(), 0.07);
  EXPECT_LT(c.BaselineM(), 0.10);
  EXPECT_LT(c.T.at<double>(0), -0.95 * c.BaselineM());
  for (const cv::Mat* m : {&c.M1, &c.M2}) {
    EXPECT_NEAR(m->at<double>(0, 0), m->at<double>(1, 1), 0.01 * m->at<double>(0, 0));
    EXPECT_NEAR(m->at<double>(0, 2), 320.0, 50.0);
    EXPECT_NEAR(m->at<double>(1, 2), 240.0, 50.0);
  }
  // Rectified right projection carries -f * baseline.
  EXPECT_NEAR(-c.P2.at<double>(0, 3) / c.P2.at<double>(0, 0), c.BaselineM(), 1e-6);
}

TEST_F(CalibrationOpenCvDoc, EpipolarErrorDetectsAWrongRig) {
  // The same rig with its baseline turned vertical: epipolar lines cross the rows.
  const StereoCalibration& c = *calibration_;
  const double b = c.BaselineM();
  const cv::Mat tx = (cv::Mat_<double>(3, 3) << 0, 0, b, 0, 0, 0, -b, 0, 0);
  const cv::Mat f_vertical = c.M2.inv().t() * tx * c.R * c.M1.inv();
  StereoCalibration vertical = c;
  vertical.F = f_vertical;
  EXPECT_NEAR(MeanEpipolarError(c, calibrator_->pairs()), c.epipolar_error, 1e-12);
  EXPECT_GT(MeanEpipolarError(vertical, calibrator_->pairs()), 20.0 * c.epipolar_error);
}

TEST_F(CalibrationOpenCvDoc, BoardPoseAgreesBetweenCameras) {
  const StereoCalibration& c = *calibration_;
  const cv::Mat left = cv::imread(std::string(kDocData) + "/left01.jpg");
  const cv::Mat right = cv::imread(std::string(kDocData) + "/right01.jpg");
  const std::optional<BoardPose> in_left = EstimateBoardPose(left, c);
  const std::optional<BoardPose> in_right = EstimateBoardPose(right, c.M2, c.D2, kBoard, kSquare);
  ASSERT_TRUE(in_left && in_right);
  EXPECT_LT(in_left->reprojection_rms_px, 0.5);
  const double z = in_left->camera_from_board.translation()[2];
  EXPECT_GT(z, 0.1);
  EXPECT_LT(z, 1.0);
  const cv::Affine3d right_from_left(cv::Matx33d(reinterpret_cast<const double*>(c.R.data)),
                                     cv::Vec3d(reinterpret_cast<const double*>(c.T.data)));
  const cv::Affine3d predicted = right_from_left * in_left->camera_from_board;
  EXPECT_LT(cv::norm(predicted.translation() - in_right->camera_from_board.translation()), 0.003);
}

}  // namespace
}  // namespace teleop::vision
