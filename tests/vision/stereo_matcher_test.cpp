#include "vision/stereo_matcher.h"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "vision/marker_drawing.h"

namespace teleop::vision {
namespace {

constexpr double kPi = std::numbers::pi;

// A rig like the real one: f = 1000 px at 1280x720, mild distortion, 0.1 m baseline.
StereoCalibration TestRig() {
  StereoCalibration c;
  c.image_size = {1280, 720};
  c.M1 = (cv::Mat_<double>(3, 3) << 1000, 0, 640, 0, 1000, 360, 0, 0, 1);
  c.M2 = (cv::Mat_<double>(3, 3) << 1005, 0, 630, 0, 1005, 365, 0, 0, 1);
  c.D1 = (cv::Mat_<double>(1, 5) << -0.1, 0.02, 0.0005, -0.0003, 0.0);
  c.D2 = (cv::Mat_<double>(1, 5) << -0.08, 0.015, -0.0004, 0.0002, 0.0);
  cv::Rodrigues(cv::Vec3d(0.01, -0.02, 0.005), c.R);
  c.T = (cv::Mat_<double>(3, 1) << -0.1, 0.001, -0.002);
  const cv::Matx33d F = FundamentalFromRig(cv::Matx33d(c.M1), cv::Matx33d(c.M2), cv::Matx33d(c.R),
                                           cv::Vec3d(c.T.at<double>(0), c.T.at<double>(1), c.T.at<double>(2)));
  c.F = cv::Mat(F);
  return c;
}

struct Marker3d {
  int edges;
  cv::Vec3d centre_m;
  cv::Vec3d tilt_rvec;  // rotation of the marker plane away from facing the cameras
};

// Projects the marker's polygon (12 mm across) and patch (22 mm) through one camera
// (with its distortion) and draws them.
void DrawMarker3d(cv::Mat& image, const Marker3d& marker, const cv::Mat& M, const cv::Mat& D, const cv::Mat& rvec,
                  const cv::Mat& tvec) {
  cv::Matx33d plane;
  cv::Rodrigues(marker.tilt_rvec, plane);
  auto project = [&](double radius_m, int count, double phase) {
    std::vector<cv::Point3d> points;
    for (int i = 0; i < count; ++i) {
      const double a = phase + 2.0 * kPi * i / count;
      points.emplace_back(cv::Point3d(marker.centre_m + plane * cv::Vec3d(radius_m * std::cos(a), radius_m * std::sin(a), 0)));
    }
    std::vector<cv::Point2d> pixels;
    cv::projectPoints(points, rvec, tvec, M, D, pixels);
    return pixels;
  };
  DrawMarker(image, project(0.006, marker.edges, 0.3 * marker.edges), project(0.011, 96, 0.0));
}

void Finish(cv::Mat& image, uint64_t seed) {
  cv::GaussianBlur(image, image, {0, 0}, 0.8);
  cv::Mat noise(image.size(), CV_16SC1);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::NORMAL, 0, 4.0);
  cv::Mat sum;
  cv::add(image, noise, sum, cv::noArray(), CV_16S);
  sum.convertTo(image, CV_8U);
}

class StereoMatcherTest : public ::testing::Test {
 protected:
  StereoCalibration rig_ = TestRig();
  cv::Mat zero_ = cv::Mat::zeros(3, 1, CV_64F);
  cv::Mat right_rvec_;

  void SetUp() override { cv::Rodrigues(rig_.R, right_rvec_); }

  // Draws `left_markers` in the left image and `right_markers` in the right one.
  void Render(const std::vector<Marker3d>& left_markers, const std::vector<Marker3d>& right_markers, cv::Mat* left,
              cv::Mat* right) {
    *left = cv::Mat(rig_.image_size, CV_8UC1, cv::Scalar(110));
    *right = cv::Mat(rig_.image_size, CV_8UC1, cv::Scalar(110));
    cv::rectangle(*left, cv::Rect(0, 560, 300, 160), cv::Scalar(20), cv::FILLED);
    cv::rectangle(*right, cv::Rect(0, 560, 260, 160), cv::Scalar(20), cv::FILLED);
    for (const auto& m : left_markers) DrawMarker3d(*left, m, rig_.M1, rig_.D1, zero_, zero_);
    for (const auto& m : right_markers) DrawMarker3d(*right, m, rig_.M2, rig_.D2, right_rvec_, rig_.T);
    Finish(*left, 1);
    Finish(*right, 2);
  }
};

std::vector<Marker3d> FourFingers() {
  return {{3, {-0.06, -0.03, 0.48}, {0.2, 0.1, 0}},
          {4, {0.0, -0.05, 0.50}, {-0.1, 0.25, 0}},
          {5, {0.05, -0.02, 0.52}, {0.3, -0.2, 0}},
          {6, {0.19, 0.12, 0.47}, {0.0, 0.35, 0}}};  // near the corner: distortion matters
}

TEST_F(StereoMatcherTest, TriangulatesFourMarkersWithinAThirdOfAMillimetre) {
  const auto markers = FourFingers();
  cv::Mat left, right;
  Render(markers, markers, &left, &right);
  StereoTracker tracker(rig_);
  const StereoResult result = tracker.Process(left, right);
  EXPECT_EQ(result.status, StereoStatus::kOk);
  EXPECT_TRUE(result.reason.empty()) << result.reason;
  EXPECT_EQ(result.left_markers.size(), 4u);
  EXPECT_EQ(result.right_markers.size(), 4u);
  const auto& observations = result.fingertips;
  ASSERT_EQ(observations.size(), 4u);
  for (size_t i = 0; i < markers.size(); ++i) {
    const auto& obs = observations[i];
    EXPECT_EQ(obs.edges, markers[i].edges);
    ASSERT_TRUE(obs.detected) << obs.finger;
    const cv::Vec3d position(obs.position_m[0], obs.position_m[1], obs.position_m[2]);
    EXPECT_LT(cv::norm(position - markers[i].centre_m) * 1000.0, 0.3) << obs.finger;
    EXPECT_LT(obs.epipolar_px, 0.5) << obs.finger;
    std::vector<cv::Point2d> projected;
    cv::projectPoints(std::vector<cv::Point3d>{cv::Point3d(markers[i].centre_m)}, zero_, zero_, rig_.M1, rig_.D1, projected);
    EXPECT_LT(cv::norm(cv::Point2d(obs.left_px[0], obs.left_px[1]) - projected[0]), 0.3) << obs.finger;
  }
  EXPECT_EQ(observations[0].finger, "thumb");
  EXPECT_EQ(observations[3].finger, "ring");
}

TEST_F(StereoMatcherTest, SameEdgeCountCandidatesAreResolvedByTheEpipolarCheck) {
  const Marker3d index{4, {0.0, -0.05, 0.50}, {0, 0, 0}};
  const Marker3d decoy{4, {0.02, 0.06, 0.50}, {0, 0, 0}};  // a second square seen by the right camera only
  cv::Mat left, right;
  Render({index}, {decoy, index}, &left, &right);
  StereoTracker tracker(rig_);
  const StereoResult result = tracker.Process(left, right);
  EXPECT_EQ(result.right_markers.size(), 2u);
  const auto& observations = result.fingertips;
  ASSERT_TRUE(observations[1].detected);
  const cv::Vec3d position(observations[1].position_m[0], observations[1].position_m[1], observations[1].position_m[2]);
  EXPECT_LT(cv::norm(position - index.centre_m) * 1000.0, 0.3);
  EXPECT_FALSE(observations[0].detected);
}

TEST_F(StereoMatcherTest, FingerSeenByOneCameraOnlyIsNotDetected) {
  auto markers = FourFingers();
  const std::vector<Marker3d> right_markers(markers.begin(), markers.begin() + 2);  // middle and ring hidden on the right
  cv::Mat left, right;
  Render(markers, right_markers, &left, &right);
  StereoTracker tracker(rig_);
  const auto observations = tracker.Process(left, right).fingertips;
  ASSERT_EQ(observations.size(), 4u);
  EXPECT_TRUE(observations[0].detected);
  EXPECT_TRUE(observations[1].detected);
  EXPECT_FALSE(observations[2].detected);
  EXPECT_FALSE(observations[3].detected);
}

TEST_F(StereoMatcherTest, PairsOffTheEpipolarLineAreRejected) {
  const StereoMatcher matcher(rig_, {{"index", 4}});
  std::vector<cv::Point2d> left_px, right_px;
  cv::projectPoints(std::vector<cv::Point3d>{{0.03, 0.02, 0.6}}, zero_, zero_, rig_.M1, rig_.D1, left_px);
  cv::projectPoints(std::vector<cv::Point3d>{{0.03, 0.02, 0.6}}, right_rvec_, rig_.T, rig_.M2, rig_.D2, right_px);
  MarkerDetection l, r;
  l.edges = r.edges = 4;
  l.centroid_px = left_px[0];
  r.centroid_px = right_px[0];
  auto observations = matcher.Match({l}, {r});
  ASSERT_TRUE(observations[0].detected);
  EXPECT_LT(observations[0].epipolar_px, 1e-6);
  EXPECT_NEAR(observations[0].position_m[2], 0.6, 1e-9);
  r.centroid_px.y += 5.0;  // 5 px off its epipolar line
  observations = matcher.Match({l}, {r});
  EXPECT_FALSE(observations[0].detected);
  r.centroid_px.y -= 5.0;
  r.edges = 5;  // a different finger's marker
  EXPECT_FALSE(matcher.Match({l}, {r})[0].detected);
  EXPECT_FALSE(matcher.Match({}, {})[0].detected);
}

TEST_F(StereoMatcherTest, RefusesBadFingerTablesCalibrationsAndImages) {
  EXPECT_THROW(StereoMatcher(rig_, {{"index", 4}, {"ring", 4}}), std::invalid_argument);
  EXPECT_THROW(StereoMatcher(rig_, {{"index", 4}, {"index", 5}}), std::invalid_argument);
  EXPECT_THROW(StereoMatcher(rig_, {{"index", 9}}), std::invalid_argument);
  EXPECT_THROW(StereoMatcher(rig_, {{"", 4}}), std::invalid_argument);
  StereoCalibration broken = rig_;
  broken.M1 = cv::Mat();
  EXPECT_THROW(StereoMatcher{broken}, std::invalid_argument);
  broken = rig_;
  broken.T = cv::Mat::zeros(2, 1, CV_64F);
  EXPECT_THROW(StereoMatcher{broken}, std::invalid_argument);
  MatcherOptions options;
  options.max_epipolar_px = 0;
  EXPECT_THROW(StereoMatcher(rig_, DefaultFingerMarkers(), options), std::invalid_argument);
  EXPECT_THROW(StereoTracker({{"index", 4}, {"ring", 4}}), std::invalid_argument);
  EXPECT_THROW(StereoTracker(rig_, {{"index", 2}}), std::invalid_argument);
}

TEST_F(StereoMatcherTest, UnusableImagesAreAStatusWithAReasonNotAThrow) {
  StereoTracker tracker(rig_);
  const cv::Mat good(rig_.image_size, CV_8UC1, cv::Scalar(100)), small(360, 640, CV_8UC1, cv::Scalar(100));
  StereoResult result;
  ASSERT_NO_THROW(result = tracker.Process(good, cv::Mat()));
  EXPECT_EQ(result.status, StereoStatus::kBadImages);
  EXPECT_TRUE(result.images_refused());
  EXPECT_NE(result.reason.find("same size"), std::string::npos) << result.reason;
  ASSERT_EQ(result.fingertips.size(), 4u);
  for (const auto& tip : result.fingertips) EXPECT_FALSE(tip.detected) << tip.finger;
  EXPECT_EQ(tracker.Process(good, small).status, StereoStatus::kBadImages);
  const cv::Mat deep(rig_.image_size, CV_16UC1, cv::Scalar(100));
  ASSERT_NO_THROW(result = tracker.Process(good, deep));
  EXPECT_EQ(result.status, StereoStatus::kBadImages);
  EXPECT_NE(result.reason.find("8-bit"), std::string::npos) << result.reason;
  result = tracker.Process(small, small);
  EXPECT_EQ(result.status, StereoStatus::kWrongSize);
  EXPECT_NE(result.reason.find("640x360 but the calibration is for"), std::string::npos) << result.reason;
  EXPECT_TRUE(result.left_markers.empty());
  result = tracker.Process(good, good);
  EXPECT_TRUE(result.ok());
  EXPECT_EQ(result.fingertips.size(), 4u);
}

TEST_F(StereoMatcherTest, UncalibratedTrackerDetectsButDoesNotTriangulateUntilCalibrated) {
  const auto markers = FourFingers();
  cv::Mat left, right;
  Render(markers, markers, &left, &right);
  StereoTracker tracker;
  EXPECT_FALSE(tracker.calibrated());
  StereoResult result = tracker.Process(left, right);
  EXPECT_EQ(result.status, StereoStatus::kNotCalibrated);
  EXPECT_FALSE(result.images_refused());
  EXPECT_FALSE(result.reason.empty());
  EXPECT_EQ(result.left_markers.size(), 4u);
  EXPECT_EQ(result.right_markers.size(), 4u);
  ASSERT_EQ(result.fingertips.size(), 4u);
  for (const auto& tip : result.fingertips) EXPECT_FALSE(tip.detected) << tip.finger;
  // Any size is accepted before a calibration says which.
  const cv::Mat small(360, 640, CV_8UC1, cv::Scalar(100));
  EXPECT_EQ(tracker.Process(small, small).status, StereoStatus::kNotCalibrated);

  StereoCalibration broken = rig_;
  broken.M1 = cv::Mat();
  EXPECT_THROW(tracker.SetCalibration(broken), std::invalid_argument);
  EXPECT_FALSE(tracker.calibrated());  // a refused calibration changes nothing
  tracker.SetCalibration(rig_);
  EXPECT_TRUE(tracker.calibrated());
  result = tracker.Process(left, right);
  EXPECT_EQ(result.status, StereoStatus::kOk);
  for (const auto& tip : result.fingertips) EXPECT_TRUE(tip.detected) << tip.finger;
  EXPECT_EQ(tracker.Process(small, small).status, StereoStatus::kWrongSize);
}

TEST(StereoMatcherTriangulation, RecoversSyntheticPoints) {
  cv::Matx33d R;
  cv::Rodrigues(cv::Vec3d(0.02, -0.05, 0.01), R);
  const cv::Vec3d T(-0.12, 0.002, 0.004);
  cv::RNG rng(42);
  for (int i = 0; i < 50; ++i) {
    const cv::Vec3d X(rng.uniform(-0.3, 0.3), rng.uniform(-0.2, 0.2), rng.uniform(0.2, 2.0));
    const cv::Vec3d Y = R * X + T;
    const cv::Point2d l(X[0] / X[2], X[1] / X[2]), r(Y[0] / Y[2], Y[1] / Y[2]);
    cv::Vec3d estimate;
    ASSERT_TRUE(TriangulatePoint(R, T, l, r, 1000.0, 1000.0, &estimate));
    EXPECT_LT(cv::norm(estimate - X), 1e-9);
    const cv::Matx33d K(1000, 0, 640, 0, 1000, 360, 0, 0, 1);
    const cv::Matx33d F = FundamentalFromRig(K, K, R, T);
    const cv::Point2d lp(1000 * l.x + 640, 1000 * l.y + 360), rp(1000 * r.x + 640, 1000 * r.y + 360);
    EXPECT_LT(EpipolarDistancePx(F, lp, rp), 1e-6);
    // Moving the right point along the epipolar-line normal by 2 px gives 2 px.
    const cv::Vec3d line = F * cv::Vec3d(lp.x, lp.y, 1.0);
    const cv::Point2d normal = cv::Point2d(line[0], line[1]) / std::hypot(line[0], line[1]);
    EXPECT_NEAR(EpipolarDistancePx(F, lp, rp + 2.0 * normal), 2.0, 0.05);
  }
  cv::Vec3d estimate;
  // Behind the cameras.
  EXPECT_FALSE(TriangulatePoint(cv::Matx33d::eye(), T, {0.1, 0.0}, {0.4, 0.0}, 1000, 1000, &estimate));
}

}  // namespace
}  // namespace teleop::vision
