#include "vision/marker_detector.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "vision/marker_drawing.h"
#include "vision/marker_shape.h"

namespace teleop::vision {
namespace {

constexpr double kPi = std::numbers::pi;

// Draws a marker (polygon `diameter_px` across its vertices on a round patch
// `patch_ratio` times wider) tilted by `tilt_deg` about an in-plane axis at `axis_deg`,
// seen by a pinhole 1000 px-units away. Returns the area centroid of the drawn polygon.
cv::Point2d AddMarker(cv::Mat& image, cv::Point2d centre, double diameter_px, int edges,
                      double rotation, double tilt_deg = 0.0, double axis_deg = 0.0,
                      double patch_ratio = 1.8, std::vector<cv::Point2d>* corners = nullptr) {
  const double distance = 1000.0;
  const double axis = axis_deg * kPi / 180.0;
  cv::Matx33d R;
  cv::Rodrigues(cv::Vec3d(std::cos(axis), std::sin(axis), 0) * (tilt_deg * kPi / 180.0), R);
  auto project = [&](const std::vector<cv::Point2d>& points) {
    std::vector<cv::Point2d> out;
    for (const auto& p : points) {
      const cv::Vec3d q = R * cv::Vec3d(p.x, p.y, 0);
      out.emplace_back(centre.x + distance * q[0] / (distance + q[2]),
                       centre.y + distance * q[1] / (distance + q[2]));
    }
    return out;
  };
  const auto polygon = project(RegularPolygon({0, 0}, diameter_px / 2, edges, rotation));
  DrawMarker(image, polygon, project(RegularPolygon({0, 0}, diameter_px / 2 * patch_ratio, 96)));
  if (corners) *corners = polygon;
  return PolygonCentroid(polygon);
}

// Lighting gradient (brightness falls by `gradient` from left to right), blur, noise.
void Finish(cv::Mat& image, double blur_sigma, double noise_sigma, double gradient, uint64_t seed) {
  cv::Mat f;
  image.convertTo(f, CV_32F);
  const int channels = f.channels();
  for (int y = 0; y < f.rows && gradient > 0; ++y) {
    float* row = f.ptr<float>(y);
    for (int x = 0; x < f.cols * channels; ++x)
      row[x] *= static_cast<float>(1.0 - gradient * (x / channels) / f.cols);
  }
  if (blur_sigma > 0) cv::GaussianBlur(f, f, {0, 0}, blur_sigma);
  if (noise_sigma > 0) {
    cv::Mat noise(f.size(), f.type());
    cv::RNG rng(seed);
    rng.fill(noise, cv::RNG::NORMAL, 0, noise_sigma);
    f += noise;
  }
  f.convertTo(image, CV_8U);
}

// The reasons of the last Detect's refusals, for failure messages.
std::string Refusals(const MarkerDetector& detector) {
  std::string out;
  for (const RefusedMarker& r : detector.refused()) {
    out += std::string(" [") + MarkerRefusalName(r.reason) + " at " +
           std::to_string(r.centre_px.x) + "," + std::to_string(r.centre_px.y) + "]";
  }
  return out;
}

// The detection nearest to `at`, or nullptr if none within `radius` px.
const MarkerDetection* Near(const MarkerList& markers, cv::Point2d at, double radius = 4.0) {
  const MarkerDetection* best = nullptr;
  for (const auto& m : markers) {
    if (cv::norm(m.centroid_px - at) < radius &&
        (!best || cv::norm(m.centroid_px - at) < cv::norm(best->centroid_px - at))) {
      best = &m;
    }
  }
  return best;
}

TEST(MarkerDetectorTest, FindsEveryEdgeCountAtEverySize) {
  MarkerDetector detector;
  int case_index = 0;
  for (double size : {12.0, 16.0, 24.0, 40.0, 60.0}) {
    for (int edges = 3; edges <= 8; ++edges) {
      for (double rotation : {0.1, 1.3}) {
        cv::Mat image(200, 200, CV_8UC1, cv::Scalar(120));
        const cv::Point2d truth = AddMarker(image, {100.3 + case_index % 3, 99.6 - case_index % 2},
                                            size, edges, rotation);
        Finish(image, 0.8, 5.0, 0.0, 100 + case_index++);
        const MarkerList markers = detector.Detect(image);
        ASSERT_EQ(markers.size(), 1u)
            << "size " << size << " edges " << edges << Refusals(detector);
        EXPECT_EQ(markers[0].edges, edges) << "size " << size;
        EXPECT_LT(cv::norm(markers[0].centroid_px - truth), 0.1)
            << "size " << size << " edges " << edges;
        EXPECT_EQ(static_cast<int>(markers[0].outline.size()), edges);
      }
    }
  }
}

TEST(MarkerDetectorTest, TiltedUpTo40DegreesKeepsEdgeCountAndAreaCentroid) {
  MarkerDetector detector;
  int case_index = 0;
  for (double size : {16.0, 24.0, 40.0}) {
    for (int edges = 3; edges <= 8; ++edges) {
      for (double tilt : {20.0, 30.0, 40.0}) {
        cv::Mat image(200, 200, CV_8UC1, cv::Scalar(120));
        const double axis = 37.0 * case_index;
        const cv::Point2d truth =
            AddMarker(image, {100.2, 100.7}, size, edges, 0.4 * case_index, tilt, axis);
        Finish(image, 0.8, 5.0, 0.0, 500 + case_index++);
        const MarkerList markers = detector.Detect(image);
        ASSERT_EQ(markers.size(), 1u)
            << "size " << size << " edges " << edges << " tilt " << tilt << Refusals(detector);
        EXPECT_EQ(markers[0].edges, edges) << "size " << size << " tilt " << tilt;
        // The weighted centroid is the image's area centroid (not the image of the 3D centre).
        EXPECT_LT(cv::norm(markers[0].centroid_px - truth), 0.15)
            << "size " << size << " tilt " << tilt;
      }
    }
  }
}

TEST(MarkerDetectorTest, SmallMarkersSurviveBlurAndNoise) {
  MarkerDetector detector;
  int case_index = 0;
  for (double blur : {0.0, 0.5, 1.0}) {
    for (double noise : {0.0, 5.0, 8.0}) {
      for (int edges = 3; edges <= 6; ++edges) {
        cv::Mat image(120, 120, CV_8UC1, cv::Scalar(140));
        const cv::Point2d truth = AddMarker(image, {60.4, 59.8}, 12.0, edges, 0.2 * edges);
        Finish(image, blur, noise, 0.0, 900 + case_index++);
        const MarkerList markers = detector.Detect(image);
        ASSERT_EQ(markers.size(), 1u)
            << "blur " << blur << " noise " << noise << " edges " << edges << Refusals(detector);
        EXPECT_EQ(markers[0].edges, edges) << "blur " << blur << " noise " << noise;
        EXPECT_LT(cv::norm(markers[0].centroid_px - truth), 0.15);
      }
    }
  }
}

TEST(MarkerDetectorTest, OutlineVerticesAreTheCorners) {
  MarkerDetector detector;
  cv::Mat image(200, 200, CV_8UC1, cv::Scalar(120));
  std::vector<cv::Point2d> corners;
  AddMarker(image, {100.5, 100.25}, 40.0, 4, 0.3, 25.0, 60.0, 1.8, &corners);
  Finish(image, 0.7, 3.0, 0.0, 7);
  const MarkerList markers = detector.Detect(image);
  ASSERT_EQ(markers.size(), 1u);
  ASSERT_EQ(markers[0].outline.size(), 4u);
  for (const cv::Point2d& corner : corners) {
    double nearest = 1e9;
    for (const cv::Point2f& v : markers[0].outline)
      nearest = std::min(nearest, cv::norm(cv::Point2d(v) - corner));
    EXPECT_LT(nearest, 1.5);
  }
  EXPECT_NEAR(markers[0].area_px,
              cv::contourArea(std::vector<cv::Point2f>(corners.begin(), corners.end())), 20.0);
}

TEST(MarkerDetectorTest, LightingGradientAcrossTheImage) {
  MarkerDetector detector;
  cv::Mat image(360, 640, CV_8UC1, cv::Scalar(150));
  std::vector<cv::Point2d> truths;
  std::vector<int> edges;
  for (int i = 0; i < 6; ++i) {
    truths.push_back(
        AddMarker(image, {60.0 + 104.0 * i, 120.0 + 30.0 * (i % 3)}, 20.0, 3 + i, 0.5 * i));
    edges.push_back(3 + i);
  }
  Finish(image, 0.8, 4.0, 0.6, 11);  // the right side gets 40% of the light of the left
  const MarkerList markers = detector.Detect(image);
  EXPECT_EQ(markers.size(), 6u);
  for (size_t i = 0; i < truths.size(); ++i) {
    const MarkerDetection* m = Near(markers, truths[i]);
    ASSERT_NE(m, nullptr) << "marker " << i;
    EXPECT_EQ(m->edges, edges[i]);
    EXPECT_LT(cv::norm(m->centroid_px - truths[i]), 0.1);
  }
}

TEST(MarkerDetectorTest, RejectsDarkClutterNotSurroundedByWhite) {
  MarkerDetector detector;
  cv::Mat image(480, 640, CV_8UC1, cv::Scalar(120));
  cv::rectangle(image, cv::Rect(0, 300, 120, 180), cv::Scalar(15),
                cv::FILLED);  // black object at the border
  cv::rectangle(image, cv::Rect(180, 420, 460, 45), cv::Scalar(20),
                cv::FILLED);                                      // black sleeve band
  cv::circle(image, {250, 250}, 11, cv::Scalar(25), cv::FILLED);  // dark blob on grey
  cv::rectangle(image, cv::Rect(250, 40, 50, 50), cv::Scalar(20),
                cv::FILLED);  // dark square on grey
  cv::rectangle(image, cv::Rect(400, 200, 70, 70), cv::Scalar(230), cv::FILLED);  // white card ...
  cv::circle(image, {470, 235}, 12, cv::Scalar(20), cv::FILLED);  // ... blob half on it
  AddMarker(image, {-4.0, 100.0}, 30.0, 4, 0.0);                  // marker cut by the border
  const cv::Point2d a = AddMarker(image, {150.0, 150.0}, 24.0, 5, 0.3);
  const cv::Point2d b = AddMarker(image, {560.0, 100.0}, 16.0, 3, 0.9);
  // A dark disc on a patch is round, not a polygon.
  DrawMarker(image, RegularPolygon({380, 380}, 15, 96), RegularPolygon({380, 380}, 27, 96));
  Finish(image, 0.8, 5.0, 0.2, 21);
  const MarkerList markers = detector.Detect(image);
  EXPECT_EQ(markers.size(), 2u);
  ASSERT_NE(Near(markers, a), nullptr);
  ASSERT_NE(Near(markers, b), nullptr);
  EXPECT_EQ(Near(markers, a)->edges, 5);
  EXPECT_EQ(Near(markers, b)->edges, 3);
}

TEST(MarkerDetectorTest, NoMarkersInPlainOrTinyImages) {
  MarkerDetector detector;
  cv::Mat plain(360, 640, CV_8UC1, cv::Scalar(200));
  Finish(plain, 0.0, 5.0, 0.5, 3);
  EXPECT_TRUE(detector.Detect(plain).empty());
  EXPECT_TRUE(detector.Detect(cv::Mat(10, 10, CV_8UC1, cv::Scalar(0))).empty());
}

TEST(MarkerDetectorTest, ColourImagesGiveTheSameMarkers) {
  MarkerDetector detector;
  cv::Mat grey(240, 320, CV_8UC1, cv::Scalar(120));
  const cv::Point2d truth = AddMarker(grey, {160.0, 120.0}, 24.0, 6, 0.2);
  Finish(grey, 0.8, 4.0, 0.0, 5);
  cv::Mat bgr, bgra;
  cv::cvtColor(grey, bgr, cv::COLOR_GRAY2BGR);
  cv::cvtColor(grey, bgra, cv::COLOR_GRAY2BGRA);
  for (const cv::Mat* image : {&grey, &bgr, &bgra}) {
    const MarkerList markers = detector.Detect(*image);
    ASSERT_EQ(markers.size(), 1u);
    EXPECT_EQ(markers[0].edges, 6);
    EXPECT_LT(cv::norm(markers[0].centroid_px - truth), 0.1);
  }
}

TEST(MarkerDetectorTest, RefusesBadImagesAndOptions) {
  MarkerDetector detector;
  EXPECT_THROW(detector.Detect(cv::Mat()), std::invalid_argument);
  EXPECT_THROW(detector.Detect(cv::Mat(100, 100, CV_32FC1, cv::Scalar(0))), std::invalid_argument);
  EXPECT_THROW(detector.Detect(cv::Mat(100, 100, CV_16UC1, cv::Scalar(0))), std::invalid_argument);
  auto with = [](auto change) {
    MarkerDetectorOptions options;
    change(options);
    return options;
  };
  EXPECT_THROW(MarkerDetector(with([](auto& o) { o.min_marker_px = 2; })), std::invalid_argument);
  EXPECT_THROW(MarkerDetector(with([](auto& o) { o.max_marker_px = 8; })), std::invalid_argument);
  EXPECT_THROW(MarkerDetector(with([](auto& o) { o.min_edges = 2; })), std::invalid_argument);
  EXPECT_THROW(MarkerDetector(with([](auto& o) { o.max_edges = 9; })), std::invalid_argument);
  EXPECT_THROW(MarkerDetector(with([](auto& o) { o.min_contrast = 0; })), std::invalid_argument);
  EXPECT_THROW(MarkerDetector(with([](auto& o) { o.min_relative_contrast = 1; })),
               std::invalid_argument);
  EXPECT_THROW(MarkerDetector(with([](auto& o) { o.white_ring_ratio = 0.5; })),
               std::invalid_argument);
  EXPECT_THROW(MarkerDetector(with([](auto& o) { o.white_fraction = 1.5; })),
               std::invalid_argument);
  EXPECT_THROW(MarkerDetector(with([](auto& o) { o.ray_count = 48; })), std::invalid_argument);
  EXPECT_THROW(MarkerDetector(with([](auto& o) { o.coarse_factor = 3; })), std::invalid_argument);
  EXPECT_THROW(MarkerDetector(with([](auto& o) { o.centroid_dilate_px = -1; })),
               std::invalid_argument);
}

TEST(MarkerDetectorShape, FitsIdealPolygonProfiles) {
  for (int edges = 3; edges <= 8; ++edges) {
    const double vertex = 0.3 / edges;
    std::vector<float> radii(64);
    for (int k = 0; k < 64; ++k) {
      // Distance to the outline of a regular polygon (circumradius 10) along angle k.
      const double theta = 2.0 * kPi * k / 64 - vertex, sector = 2.0 * kPi / edges;
      double local = std::fmod(theta, sector);
      if (local < 0) local += sector;
      radii[k] = static_cast<float>(10.0 * std::cos(kPi / edges) / std::cos(local - sector / 2));
    }
    const PolygonFit fit = FitRegularPolygon(radii, 3, 8);
    EXPECT_EQ(fit.edges, edges);
    EXPECT_NEAR(fit.circumradius, 10.0, 0.05);
    EXPECT_LT(fit.residual, 0.005);
    EXPECT_NEAR(std::remainder(fit.vertex_angle - vertex, 2.0 * kPi / edges), 0.0, 0.02);
  }
  const PolygonFit circle = FitRegularPolygon(std::vector<float>(64, 5.0f), 3, 8);
  EXPECT_LT(circle.harmonic, 1e-6);
  EXPECT_THROW(FitRegularPolygon(std::vector<float>(16, 1.0f), 3, 8), std::invalid_argument);
  EXPECT_THROW(FitRegularPolygon(std::vector<float>(64, 1.0f), 5, 4), std::invalid_argument);
}

}  // namespace
}  // namespace teleop::vision
