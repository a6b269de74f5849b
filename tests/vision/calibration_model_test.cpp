#include "vision/calibration_model.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "vision/calibration.h"
#include "vision/calibration_report.h"

namespace teleop::vision {
namespace {

// Board corners projected (no images: fast) through known cameras, with seeded noise.

constexpr double kSquare = 0.025;
const cv::Size kBoard(9, 6);
const cv::Size kImage(640, 480);
const cv::Matx33d kK(520, 0, 322, 0, 518, 238, 0, 0, 1);

/// Board pose: rotation (deg about x, then y, then z), board centre at `centre_m`.
cv::Affine3d PoseAt(double rx_deg, double ry_deg, double rz_deg, cv::Vec3d centre_m) {
  const double d = CV_PI / 180.0;
  const cv::Affine3d r = cv::Affine3d(cv::Vec3d(0, 0, rz_deg * d)) *
                         cv::Affine3d(cv::Vec3d(0, ry_deg * d, 0)) *
                         cv::Affine3d(cv::Vec3d(rx_deg * d, 0, 0));
  const cv::Vec3d centre_on_board(4 * kSquare, 2.5 * kSquare, 0);
  return cv::Affine3d(r.rotation(), centre_m - r.rotation() * centre_on_board);
}

/// Twelve varied views: tilted 20-35 deg both ways, reaching all four image corners.
std::vector<cv::Affine3d> VariedPoses() {
  return {PoseAt(25, 0, 0, {-0.08, -0.06, 0.45}),    PoseAt(-25, 20, 5, {0.08, -0.06, 0.45}),
          PoseAt(20, -30, -5, {-0.08, 0.06, 0.45}),  PoseAt(-30, -20, 10, {0.08, 0.06, 0.45}),
          PoseAt(0, 35, 0, {0.0, 0.0, 0.40}),        PoseAt(35, 0, 15, {0.0, 0.0, 0.42}),
          PoseAt(-20, 25, -10, {-0.05, 0.03, 0.50}), PoseAt(25, 25, 0, {0.05, -0.03, 0.50}),
          PoseAt(-25, -25, 5, {0.02, 0.05, 0.38}),   PoseAt(10, -35, 0, {-0.03, -0.04, 0.44}),
          PoseAt(30, 10, -15, {0.06, 0.0, 0.47}),    PoseAt(-10, 30, 20, {-0.06, 0.0, 0.47})};
}

/// Views of a board kept parallel to the image (tilt under 3 deg), all over the image.
std::vector<cv::Affine3d> FrontoParallelPoses() {
  std::vector<cv::Affine3d> poses;
  int k = 0;
  for (double y : {-0.07, 0.0, 0.07})
    for (double x : {-0.09, 0.0, 0.09}) {
      poses.push_back(
          PoseAt(2.0 * ((k % 3) - 1), 1.5 * ((k % 2) * 2 - 1), 5.0 * k, {x, y, 0.45 + 0.01 * k}));
      ++k;
    }
  return poses;
}

/// The corners of every pose through (kK, `distortion`), with N(0, sigma) px noise.
std::vector<std::vector<cv::Point2f>> Project(const std::vector<cv::Affine3d>& poses,
                                              const cv::Mat& distortion, double sigma_px,
                                              uint64_t seed) {
  cv::RNG rng(seed);
  const std::vector<cv::Point3f> object = BoardPoints(kBoard, kSquare);
  std::vector<std::vector<cv::Point2f>> views;
  for (const cv::Affine3d& pose : poses) {
    std::vector<cv::Point2f> px;
    cv::projectPoints(object, pose.rvec(), pose.translation(), kK, distortion, px);
    for (cv::Point2f& p : px) p += cv::Point2f(rng.gaussian(sigma_px), rng.gaussian(sigma_px));
    views.push_back(px);
  }
  return views;
}

cv::Mat Distortion(double k1, double k2, double p1, double p2) {
  return (cv::Mat_<double>(1, 5) << k1, k2, p1, p2, 0.0);
}

TEST(CalibrationModel, NamesEveryModelSimplestFirst) {
  const std::vector<DistortionModel> all = AllDistortionModels();
  ASSERT_EQ(all.size(), 5u);
  std::vector<std::string> names;
  for (DistortionModel m : all) names.push_back(DistortionModelName(m));
  EXPECT_EQ(names, (std::vector<std::string>{"none", "k1", "k1,k2", "k1,k2,p1,p2", "rational"}));
  EXPECT_TRUE(DistortionModelFlags(DistortionModel::kRational) & cv::CALIB_RATIONAL_MODEL);
  EXPECT_TRUE(DistortionModelFlags(DistortionModel::kNone) & cv::CALIB_FIX_K1);
}

TEST(CalibrationModel, PicksThePinholeForALensWithoutDistortion) {
  const IntrinsicsFit fit = FitIntrinsics(Project(VariedPoses(), Distortion(0, 0, 0, 0), 0.05, 1),
                                          kBoard, kSquare, kImage);
  EXPECT_EQ(DistortionModelName(fit.model), "none");
  ASSERT_EQ(fit.scores.size(), 5u);
  // The held-out error of the right model is the noise (0.05 px per axis: 0.07 px in 2D).
  EXPECT_NEAR(fit.scores[0].heldout_rms_px, 0.05 * std::sqrt(2.0), 0.02);
  EXPECT_EQ(fit.camera_from_board.size(), VariedPoses().size());
}

TEST(CalibrationModel, PicksRadialDistortionWhenTheLensHasIt) {
  // k1, k2 only: the pinhole and k1 alone leave residuals far above the 0.05 px noise.
  const IntrinsicsFit fit = FitIntrinsics(
      Project(VariedPoses(), Distortion(-0.25, 0.12, 0, 0), 0.05, 2), kBoard, kSquare, kImage);
  EXPECT_EQ(DistortionModelName(fit.model), "k1,k2");
  EXPECT_GT(fit.scores[0].heldout_rms_px, 5.0 * fit.scores[2].heldout_rms_px);
  EXPECT_NEAR(fit.distortion.at<double>(0), -0.25, 0.02);
  EXPECT_EQ(fit.distortion.at<double>(2), 0.0);  // tangential held at zero
}

TEST(CalibrationModel, StdDevsMatchTheScatterOfTheEstimates) {
  // Eight noise draws of the same views: the principal point's scatter is of the size of
  // the std dev OpenCV reports for one draw (within a factor 2.5 either way).
  IntrinsicsOptions pinhole;
  pinhole.models = {DistortionModel::kNone};
  std::vector<double> cx;
  double reported = 0.0;
  for (uint64_t seed = 10; seed < 18; ++seed) {
    const IntrinsicsFit fit =
        FitIntrinsics(Project(VariedPoses(), Distortion(0, 0, 0, 0), 0.2, seed), kBoard, kSquare,
                      kImage, pinhole);
    EXPECT_EQ(fit.scores.size(), 1u);
    cx.push_back(fit.camera_matrix.at<double>(0, 2));
    reported += fit.std_devs[2] / 8.0;
    EXPECT_EQ(fit.std_devs.size(), 18u);
    EXPECT_GT(fit.std_devs[0], 0.0);
  }
  double mean = 0.0, sq = 0.0;
  for (double v : cx) mean += v / cx.size();
  for (double v : cx) sq += (v - mean) * (v - mean);
  const double scatter = std::sqrt(sq / (cx.size() - 1));
  EXPECT_GT(scatter, reported / 2.5);
  EXPECT_LT(scatter, reported * 2.5);
  EXPECT_NEAR(mean, kK(0, 2), 3.0 * reported);
}

TEST(CalibrationModel, RefusesTooFewOrMalformedViews) {
  const auto views = Project(VariedPoses(), Distortion(0, 0, 0, 0), 0.05, 3);
  EXPECT_THROW(FitIntrinsics({views[0], views[1]}, kBoard, kSquare, kImage), std::invalid_argument);
  auto bad = views;
  bad[1].pop_back();
  EXPECT_THROW(FitIntrinsics(bad, kBoard, kSquare, kImage), std::invalid_argument);
  IntrinsicsOptions one_fold;
  one_fold.folds = 1;
  EXPECT_THROW(FitIntrinsics(views, kBoard, kSquare, kImage, one_fold), std::invalid_argument);
  IntrinsicsOptions no_model;
  no_model.models.clear();
  EXPECT_THROW(FitIntrinsics(views, kBoard, kSquare, kImage, no_model), std::invalid_argument);
}

// ---- Warnings: which views are missing ----

CameraReport Describe(const std::vector<cv::Affine3d>& poses, uint64_t seed) {
  const auto views = Project(poses, Distortion(0, 0, 0, 0), 0.05, seed);
  return DescribeCamera("left", FitIntrinsics(views, kBoard, kSquare, kImage), views, kImage);
}

bool AnyContains(const std::vector<std::string>& warnings, const std::string& text) {
  return std::any_of(warnings.begin(), warnings.end(),
                     [&](const std::string& w) { return w.find(text) != std::string::npos; });
}

TEST(CalibrationWarnings, FrontoParallelViewsLeaveTheFocalLengthUnconstrained) {
  const CameraReport camera = Describe(FrontoParallelPoses(), 4);
  EXPECT_EQ(camera.views_tilted, 0);
  const std::vector<std::string> warnings = CameraWarnings(camera);
  EXPECT_TRUE(AnyContains(
      warnings, "left camera: focal length and principal point not constrained: only 0 of 9"))
      << (warnings.empty() ? "no warning" : warnings.front());
  EXPECT_TRUE(
      AnyContains(warnings, "add views with the board turned 20-40 deg left, right, up and down"));
  EXPECT_TRUE(AnyContains(warnings, "boards turned left or right"));
  EXPECT_TRUE(AnyContains(warnings, "boards turned up or down"));
}

TEST(CalibrationWarnings, VariedViewsGetNone) {
  const CameraReport camera = Describe(VariedPoses(), 5);
  EXPECT_EQ(camera.views_tilted, 12);
  EXPECT_EQ(camera.corners_reached.size(), 4u);
  const std::vector<std::string> warnings = CameraWarnings(camera);
  EXPECT_TRUE(warnings.empty()) << warnings.front();
}

TEST(CalibrationWarnings, CornersNeverReachedAreNamed) {
  // Tilted views, all near the image centre: no board corner in the outer thirds.
  std::vector<cv::Affine3d> central;
  for (const cv::Affine3d& pose : VariedPoses()) {
    const cv::Vec3d centre = pose * cv::Vec3d(4 * kSquare, 2.5 * kSquare, 0);
    cv::Affine3d moved = pose;
    moved.translation(pose.translation() + cv::Vec3d(-centre[0], -centre[1], 0.8 - centre[2]));
    central.push_back(moved);
  }
  const std::vector<std::string> warnings = CameraWarnings(Describe(central, 6));
  EXPECT_TRUE(AnyContains(
      warnings, "never reached the top-left, top-right, bottom-left and bottom-right corners"))
      << (warnings.empty() ? "no warning" : warnings.front());
}

// ---- Predicted 3D error: a parallel rig worked out by hand ----

TEST(CalibrationPrediction, LeftPrincipalPointStdDevThroughAParallelRig) {
  // f = 500 px, B = 0.1 m, no distortion, Z = 0.5 m. Only sigma(cx1) = 0.5 px. For a point
  // seen at left pixel u (normalized x_l = (u - cx) / f) and right x_r = x_l - B / Z, moving
  // cx1 by s gives x_l' = x_l - s / f, Z' = B / (x_l' - x_r), X' = x_l' Z', Y' = y Z'.
  StereoCalibration c;
  c.image_size = {640, 480};
  c.M1 = (cv::Mat_<double>(3, 3) << 500, 0, 320, 0, 500, 240, 0, 0, 1);
  c.M2 = c.M1.clone();
  c.D1 = cv::Mat::zeros(1, 5, CV_64F);
  c.D2 = cv::Mat::zeros(1, 5, CV_64F);
  c.R = cv::Mat::eye(3, 3, CV_64F);
  c.T = (cv::Mat_<double>(3, 1) << -0.1, 0, 0);
  const double f = 500, b = 0.1, z = 0.5, s = 0.5;
  double sum = 0.0;
  int n = 0;
  for (int iy = -1; iy <= 1; ++iy) {
    for (int ix = -1; ix <= 1; ++ix) {
      const double xl = 0.25 * ix * 640 / f, y = 0.25 * iy * 480 / f, xr = xl - b / z;
      if (320 + f * xr < 0) continue;
      const double xl2 = xl - s / f, z2 = b / (xl2 - xr);
      const double dx = xl2 * z2 - xl * z, dy = y * z2 - y * z, dz = z2 - z;
      sum += dx * dx + dy * dy + dz * dz;
      ++n;
    }
  }
  ASSERT_EQ(n, 9);  // the whole grid is in both images
  std::vector<double> left_std(18, 0.0), none(18, 0.0);
  left_std[2] = s;
  EXPECT_NEAR(PredictedTriangulationErrorMm(c, left_std, none, z), 1e3 * std::sqrt(sum / n), 1e-3);
  EXPECT_EQ(PredictedTriangulationErrorMm(c, none, none, z), 0.0);
  EXPECT_THROW(PredictedTriangulationErrorMm(c, none, none, 0.0), std::invalid_argument);

  // The jackknife of two solutions with cx1 moved by +s and -s: per point the variance is
  // 1/2 (|P+ - mean|^2 + |P- - mean|^2) = |P+ - P-|^2 / 4, to first order the propagated
  // variance of a std dev s.
  std::vector<StereoCalibration> moved(2, c);
  for (int k = 0; k < 2; ++k) {
    moved[k].M1 = c.M1.clone();
    moved[k].M1.at<double>(0, 2) += k == 0 ? s : -s;
  }
  EXPECT_NEAR(JackknifeTriangulationErrorMm(c, moved, z), 1e3 * std::sqrt(sum / n),
              0.01 * 1e3 * std::sqrt(sum / n));
  EXPECT_NEAR(JackknifeTriangulationErrorMm(c, {c, c, c}, z), 0.0, 1e-9);
  EXPECT_EQ(JackknifeTriangulationErrorMm(c, {moved[0]}, z), 0.0);  // one solution: no spread
  EXPECT_THROW(JackknifeTriangulationErrorMm(c, moved, -1.0), std::invalid_argument);
}

// ---- OpenCV's own stereo pairs (Debian opencv-doc, installed by scripts/setup) ----

constexpr const char* kDocData = "/usr/share/doc/opencv-doc/examples/data";

TEST(CalibrationModelOpenCvDoc, ChoosesADistortedModelWithSmallStdDevs) {
  if (!std::filesystem::is_regular_file(std::string(kDocData) + "/left01.jpg"))
    GTEST_SKIP() << kDocData
                 << "/left01.jpg is missing: install the opencv-doc package (scripts/setup)";
  StereoCalibrator calibrator(kBoard, kSquare);
  for (const char* id :
       {"01", "02", "03", "04", "05", "06", "07", "08", "09", "11", "12", "13", "14"}) {
    calibrator.AddPair(cv::imread(std::string(kDocData) + "/left" + id + ".jpg"),
                       cv::imread(std::string(kDocData) + "/right" + id + ".jpg"));
  }
  ASSERT_EQ(calibrator.pairs().size(), 13u);
  const CalibrationResult result = calibrator.SolveWithReport(0.4);
  for (const CameraReport* camera : {&result.report.left, &result.report.right}) {
    const IntrinsicsFit& fit = camera->fit;
    SCOPED_TRACE(camera->camera + " camera, model " + DistortionModelName(fit.model));
    // A visibly barrel-distorted webcam: the pinhole leaves pixels of error, the chosen model
    // a fraction of one; the model has radial terms.
    EXPECT_NE(fit.model, DistortionModel::kNone);
    EXPECT_NE(fit.model, DistortionModel::kK1);
    EXPECT_GT(fit.scores[0].heldout_rms_px,
              3.0 * fit.scores[static_cast<int>(fit.model)].heldout_rms_px);
    EXPECT_LT(fit.scores[static_cast<int>(fit.model)].heldout_rms_px, 0.5);
    // Focal length known to about 0.5 %, principal point to a few px (OpenCV's sample
    // calibration of the left camera: f 535.9, c (342.3, 235.6)).
    const double fx = fit.camera_matrix.at<double>(0, 0);
    EXPECT_GT(fit.std_devs[0], 0.0);
    EXPECT_LT(fit.std_devs[0] / fx, 0.01);
    EXPECT_LT(fit.std_devs[2], 5.0);
    EXPECT_LT(fit.std_devs[3], 5.0);
    EXPECT_NEAR(fx, 536.0, 15.0);
  }
  EXPECT_NEAR(result.report.left.fit.camera_matrix.at<double>(0, 2), 342.3, 10.0);
  EXPECT_NEAR(result.report.left.fit.camera_matrix.at<double>(1, 2), 235.6, 10.0);
  EXPECT_GT(result.report.predicted_error_mm, 0.0);
  EXPECT_LT(result.report.predicted_error_mm, 5.0);
  EXPECT_EQ(result.report.working_distance_m, 0.4);
}

}  // namespace
}  // namespace teleop::vision
