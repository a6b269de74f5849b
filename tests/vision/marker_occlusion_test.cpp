// The paper's position identification ("surrounded by a larger white area") and the
// occlusion tests of MarkerDetector, on images the tests draw.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "vision/marker_detector.h"
#include "vision/marker_drawing.h"
#include "vision/marker_smear.h"
#include "vision/stereo_matcher.h"

namespace teleop::vision {
namespace {

constexpr double kPi = std::numbers::pi;
// The printed marker: a polygon 15 mm across its vertices on a 22 mm patch.
constexpr double kPolygonMm = 15.0, kPatchRatio = 22.0 / 15.0;

// Draws a marker `diameter_px` across its vertices; returns its area centroid.
cv::Point2d AddMarker(cv::Mat& image, cv::Point2d centre, double diameter_px, int edges,
                      double rotation) {
  const auto polygon = RegularPolygon(centre, diameter_px / 2, edges, rotation);
  DrawMarker(image, polygon, RegularPolygon(centre, diameter_px / 2 * kPatchRatio, 96));
  return PolygonCentroid(polygon);
}

// Blur and seeded noise, like a camera.
void Finish(cv::Mat& image, double blur_sigma, double noise_sigma, uint64_t seed) {
  cv::Mat f;
  image.convertTo(f, CV_32F);
  if (blur_sigma > 0) cv::GaussianBlur(f, f, {0, 0}, blur_sigma);
  cv::Mat noise(f.size(), f.type());
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::NORMAL, 0, noise_sigma);
  f += noise;
  f.convertTo(image, CV_8U);
}

// The detection nearest to `at` within `radius` px, or nullptr.
const MarkerDetection* Near(const MarkerList& markers, cv::Point2d at, double radius) {
  const MarkerDetection* best = nullptr;
  for (const auto& m : markers) {
    if (cv::norm(m.centroid_px - at) < radius &&
        (!best || cv::norm(m.centroid_px - at) < cv::norm(best->centroid_px - at))) {
      best = &m;
    }
  }
  return best;
}

// The refusal nearest to `at` within `radius` px, or nullptr.
const RefusedMarker* RefusedNear(const MarkerDetector& detector, cv::Point2d at, double radius) {
  for (const RefusedMarker& r : detector.refused()) {
    if (cv::norm(r.centre_px - at) < radius) return &r;
  }
  return nullptr;
}

/// Covers a marker of radius `r` at `centre` by `cover` of its radius from direction `u`:
/// occluder 0 is another marker on its white patch (two fingers together), 1 a grey finger.
void DrawOccluder(cv::Mat& image, cv::Point2d centre, cv::Point2d u, double r, double cover,
                  int occluder) {
  if (occluder == 0) {
    const double patch_r = r * kPatchRatio;
    const cv::Point2d other = centre + u * (r * (1.0 - cover) + patch_r);
    DrawMarker(image, RegularPolygon(other, r, 4, 0.3), RegularPolygon(other, patch_r, 96));
  } else {
    const cv::Point2d tip = centre + u * (r * (1.0 - cover));
    const cv::Point2d normal(-u.y, u.x);
    DrawMarker(image,
               {tip + normal * 8.0, tip - normal * 8.0, tip - normal * 8.0 + u * 120.0,
                tip + normal * 8.0 + u * 120.0},
               {}, 168.0, 0.0);
  }
}

TEST(MarkerPositionTest, DarkPolygonOnGreyIsRefusedHoweverDark) {
  MarkerDetector detector;
  for (const double background : {110.0, 128.0, 150.0}) {
    // Ink 0..25 on these greys: a relative contrast of 0.63..1, past the 0.6 that
    // let such clutter through before the patch test (the case was 0.68).
    for (const double ink : {0.0, 15.0, 25.0}) {
      cv::Mat image(240, 320, CV_8UC1, cv::Scalar(background));
      // Clutter: dark hexagons (and a square) of marker size straight on the grey.
      const cv::Point2d clutter[] = {{60, 60}, {160, 60}, {60, 180}};
      DrawMarker(image, RegularPolygon(clutter[0], 15, 6, 0.2), {}, ink, 0);
      DrawMarker(image, RegularPolygon(clutter[1], 12, 6, 0.7), {}, ink, 0);
      DrawMarker(image, RegularPolygon(clutter[2], 18, 4, 0.4), {}, ink, 0);
      const cv::Point2d truth = AddMarker(image, {250.3, 160.6}, 30.0, 6, 0.3);
      Finish(image, 0.8, 4.0, static_cast<uint64_t>(background + ink));
      const MarkerList markers = detector.Detect(image);
      ASSERT_EQ(markers.size(), 1u) << "background " << background << " ink " << ink;
      EXPECT_EQ(markers[0].edges, 6);
      EXPECT_LT(cv::norm(markers[0].centroid_px - truth), 0.15);
      // Those refused after the white ring test (a grey ring counts) say why.
      int named = 0;
      for (const cv::Point2d& c : clutter) {
        const RefusedMarker* refused = RefusedNear(detector, c, 3.0);
        if (!refused) continue;
        ++named;
        EXPECT_EQ(refused->reason, MarkerRefusal::kNotOnPatch)
            << MarkerRefusalName(refused->reason);
      }
      EXPECT_GE(named, 2) << "background " << background << " ink " << ink;
    }
  }
}

// What each image's detector refused rides along with the stereo result, for the overlay.
TEST(MarkerPositionTest, TheTrackerReportsEachImagesRefusalsWithTheirReasons) {
  cv::Mat left(240, 320, CV_8UC1, cv::Scalar(128));
  DrawMarker(left, RegularPolygon({60, 60}, 15, 6, 0.2), {}, 10, 0);  // dark on grey
  const cv::Point2d truth = AddMarker(left, {250.3, 160.6}, 30.0, 6, 0.3);
  Finish(left, 0.8, 4.0, 3);
  cv::Mat right(240, 320, CV_8UC1, cv::Scalar(128));
  AddMarker(right, {240.3, 160.6}, 30.0, 6, 0.3);
  Finish(right, 0.8, 4.0, 4);
  StereoTracker tracker;
  const StereoResult result = tracker.Process(left, right);
  ASSERT_EQ(result.left_markers.size(), 1u);
  EXPECT_LT(cv::norm(result.left_markers[0].centroid_px - truth), 0.15);
  ASSERT_EQ(result.left_refused.size(), 1u);
  EXPECT_LT(cv::norm(result.left_refused[0].centre_px - cv::Point2d(60, 60)), 3.0);
  EXPECT_EQ(result.left_refused[0].reason, MarkerRefusal::kNotOnPatch);
  EXPECT_TRUE(result.right_refused.empty());
}

TEST(MarkerPositionTest, MarkerOnItsPatchIsFoundOnDarkAndBrightSurroundings) {
  MarkerDetector detector;
  // Sleeve (18), wall (145) and skin (168) around the patch (238), as the synthetic hand.
  for (const double surround : {18.0, 145.0, 168.0}) {
    cv::Mat image(160, 160, CV_8UC1, cv::Scalar(surround));
    const auto polygon = RegularPolygon({80.4, 79.7}, 16.0, 3, 0.5);
    DrawMarker(image, polygon, RegularPolygon({80.4, 79.7}, 16.0 * kPatchRatio, 96), 22.0, 238.0);
    Finish(image, 0.8, 4.0, 3);
    const MarkerList markers = detector.Detect(image);
    ASSERT_EQ(markers.size(), 1u) << "surround " << surround;
    EXPECT_EQ(markers[0].edges, 3);
    EXPECT_LT(cv::norm(markers[0].centroid_px - PolygonCentroid(polygon)), 0.15);
  }
}

// What an occluder did to one marker.
struct OcclusionCase {
  std::string what;
  bool found = false;
  double error_mm = 0.0;
  std::string reason;  ///< of the refusal when not found
};

TEST(MarkerOcclusionTest, PartlyCoveredMarkersAreRefusedOrAccurate) {
  MarkerDetector detector;
  const double diameter = 36.0, mm_per_px = kPolygonMm / diameter;
  std::vector<OcclusionCase> cases;
  int refused_occluded = 0, seed = 0;
  for (int edges = 3; edges <= 6; ++edges) {
    for (int direction = 0; direction < 4; ++direction) {
      const double angle = 2.0 * kPi * direction / 4 + 0.4 * edges;
      const cv::Point2d u(std::cos(angle), std::sin(angle));
      // Another marker's white patch (as in a pinch) and a finger of skin grey coming in
      // from `u`, covering 10..40 % of the polygon's radius.
      for (const double cover : {0.1, 0.25, 0.4}) {
        for (const int occluder : {0, 1}) {
          cv::Mat image(200, 200, CV_8UC1, cv::Scalar(145));
          const cv::Point2d centre(100.3, 99.8);
          const cv::Point2d truth = AddMarker(image, centre, diameter, edges, 0.2 * direction);
          const double r = diameter / 2;
          DrawOccluder(image, centre, u, r, cover, occluder);
          Finish(image, 0.8, 4.0, 40 + seed++);
          const MarkerList markers = detector.Detect(image);
          OcclusionCase c;
          c.what = "edges " + std::to_string(edges) + " direction " + std::to_string(direction) +
                   " cover " + std::to_string(cover) +
                   (occluder == 0 ? " by a patch" : " by a finger");
          const MarkerDetection* m = Near(markers, truth, r);
          c.found = m != nullptr && m->edges == edges;
          if (m) c.error_mm = cv::norm(m->centroid_px - truth) * mm_per_px;
          if (!m) {
            const RefusedMarker* refused = RefusedNear(detector, truth, r);
            c.reason = refused ? MarkerRefusalName(refused->reason) : "nothing";
            if (refused && refused->reason == MarkerRefusal::kOccluded) ++refused_occluded;
          }
          cases.push_back(c);
        }
      }
    }
  }
  int found = 0;
  double max_error_mm = 0.0;
  for (const OcclusionCase& c : cases) {
    if (!c.found) {
      std::printf("%s: %s\n", c.what.c_str(), c.reason.c_str());
      continue;
    }
    ++found;
    max_error_mm = std::max(max_error_mm, c.error_mm);
    EXPECT_LT(c.error_mm, 1.0) << c.what;
  }
  std::printf("found %d max %.3f mm, refused occluded %d of %zu\n", found, max_error_mm,
              refused_occluded, cases.size());
  // Every covered marker not found is refused with a reason, most often the occlusion.
  for (const OcclusionCase& c : cases) {
    if (!c.found) {
      EXPECT_NE(c.reason, "nothing") << c.what;
    }
  }
  EXPECT_GT(refused_occluded, (static_cast<int>(cases.size()) - found) / 2);
}

// Smears `image` by a straight motion of `length` px along `d` during the exposure (a line
// kernel, symmetric about its middle, so the mid-exposure centre stays where it was drawn).
void Smear(cv::Mat& image, cv::Point2d d, double length) {
  const int size = static_cast<int>(std::ceil(length)) | 1;
  cv::Mat kernel(size, size, CV_32F, cv::Scalar(0));
  const cv::Point2d mid(size / 2, size / 2);
  for (int i = 0; i <= 64; ++i) {
    const cv::Point2d p = mid + d * (length * (i / 64.0 - 0.5));
    kernel.at<float>(static_cast<int>(std::lround(p.y)), static_cast<int>(std::lround(p.x))) +=
        1.0f;
  }
  kernel /= cv::sum(kernel)[0];
  cv::Mat flipped;
  cv::flip(kernel, flipped, -1);
  kernel = 0.5 * (kernel + flipped);
  cv::filter2D(image, image, -1, kernel);
}

// A finger's tracked motion: its marker at `at`, sweeping `sweep` px in a frame period.
// `faint_end`: where the track says its smear fades (MarkerMotion::faint_end).
std::vector<MarkerMotion> MotionOf(int edges, cv::Point2d at, cv::Point2d sweep,
                                   int faint_end = 0) {
  return {MarkerMotion{edges, at, sweep, faint_end}};
}

// A marker smeared by a straight motion during the exposure (a line kernel of `length` px at
// `angle`): up to 12 px on its 40 px it passes as a still marker; longer smears only with its
// finger's motion (the exposure unknown: the sweep of a frame period, 1.5x the smear), and
// then its centre is the centre at mid-exposure.
TEST(MarkerOcclusionTest, MotionBlurIsNotTakenForOcclusion) {
  MarkerDetector detector;
  int seed = 0;
  for (int edges = 3; edges <= 6; ++edges) {
    for (const double length : {4.0, 8.0, 12.0, 16.0, 20.0}) {
      const double angle = 0.7 * edges + 0.3 * length;
      const cv::Point2d d(std::cos(angle), std::sin(angle));
      cv::Mat image(200, 200, CV_8UC1, cv::Scalar(145));
      const cv::Point2d truth = AddMarker(image, {100.2, 99.6}, 40.0, edges, 0.4 * edges);
      Smear(image, d, length);
      Finish(image, 0.6, 3.0, 300 + seed++);
      const std::string what =
          "edges " + std::to_string(edges) + " smear " + std::to_string(static_cast<int>(length));
      const auto why = [&] {
        std::string out;
        for (const RefusedMarker& r : detector.refused())
          out += std::string(" ") + MarkerRefusalName(r.reason);
        return out;
      };
      const MarkerList still = detector.Detect(image);
      if (length <= 12.0) {
        ASSERT_EQ(still.size(), 1u) << what << why();
        EXPECT_EQ(still[0].edges, edges) << what;
        // The weighted centroid's mask is the thresholded region: a long smear of a triangle
        // (asymmetric about its centre) pulls it by up to ~1.2 px (0.45 mm) here.
        EXPECT_LT(cv::norm(still[0].centroid_px - truth) * kPolygonMm / 40.0, 0.5) << what;
      }
      const std::vector<MarkerMotion> motion = MotionOf(edges, truth, d * (1.5 * length));
      const MarkerList moving = detector.Detect(image, motion);
      if (edges == 3 && length == 20.0) {
        // Half its size: the triangle's corner across the motion is gone (no polygon left to
        // identify), so it is refused, never reported with another edge count.
        EXPECT_TRUE(moving.empty()) << why();
        continue;
      }
      ASSERT_EQ(moving.size(), 1u) << what << why();
      EXPECT_EQ(moving[0].edges, edges) << what;
      EXPECT_LT(cv::norm(moving[0].centroid_px - truth) * kPolygonMm / 40.0,
                length <= 12.0 ? 0.5 : 0.8)
          << what;
    }
  }
}

// A smear needs the finger's motion to explain it: too slow a finger, a motion across the
// smear, another finger's motion or one predicted elsewhere, and the long smear is refused as
// occluded. (The length is only bounded by the sweep: a 4 px allowance along the right
// direction already lets this 18 px smear through.)
TEST(MarkerOcclusionTest, ASmearNotAlongItsFingersMotionIsRefused) {
  MarkerDetector detector;
  const cv::Point2d d(0.8, 0.6), across(-0.6, 0.8);
  // (A hexagon smeared by 18 px still passes as a still marker; a triangle is refused.)
  for (int edges = 4; edges <= 5; ++edges) {
    cv::Mat image(200, 200, CV_8UC1, cv::Scalar(145));
    const cv::Point2d truth = AddMarker(image, {100.2, 99.6}, 40.0, edges, 0.3 * edges);
    Smear(image, d, 18.0);
    Finish(image, 0.6, 3.0, 500 + edges);
    const std::string what = "edges " + std::to_string(edges);
    ASSERT_EQ(detector.Detect(image, MotionOf(edges, truth, d * 20.0)).size(), 1u) << what;
    EXPECT_TRUE(detector.Detect(image).empty()) << what;
    EXPECT_TRUE(detector.Detect(image, MotionOf(edges, truth, d * 2.5)).empty()) << what;
    EXPECT_TRUE(detector.Detect(image, MotionOf(edges, truth, across * 20.0)).empty()) << what;
    EXPECT_TRUE(detector.Detect(image, MotionOf(edges + 1, truth, d * 20.0)).empty()) << what;
    EXPECT_TRUE(
        detector.Detect(image, MotionOf(edges, truth + cv::Point2d(40, 0), d * 20.0)).empty())
        << what;
    ASSERT_FALSE(detector.refused().empty()) << what;
    EXPECT_EQ(detector.refused()[0].reason, MarkerRefusal::kOccluded) << what;
  }
}

// A moving finger's marker partly covered (another marker's white patch, as the index's over
// the thumb in a pinch, or a finger of skin), smeared or not, with the finger's motion given:
// along the motion (where a smear would cut it) or across it. Refused, or within 1 mm.
TEST(MarkerOcclusionTest, AMovingMarkerPartlyCoveredIsRefusedNotTakenForASmear) {
  MarkerDetector detector;
  const double diameter = 36.0, r = diameter / 2, mm_per_px = kPolygonMm / diameter;
  int cases = 0, refused = 0, seed = 0;
  int refused_by_end[3] = {0, 0, 0};  // faint end 0, +1, -1
  double max_error_mm = 0.0;
  for (int edges = 3; edges <= 6; ++edges) {
    const double motion_angle = 0.9 * edges;
    const cv::Point2d d(std::cos(motion_angle), std::sin(motion_angle));
    for (const double smear : {0.0, 8.0, 14.0}) {
      for (const double side : {0.0, kPi, 0.5 * kPi}) {  // ahead, behind, across
        const cv::Point2d u(std::cos(motion_angle + side), std::sin(motion_angle + side));
        for (const double cover : {0.2, 0.4}) {
          for (const int occluder : {0, 1}) {
            cv::Mat image(160, 160, CV_8UC1, cv::Scalar(145));
            const cv::Point2d centre(80.3, 79.8);
            const cv::Point2d truth = AddMarker(image, centre, diameter, edges, 0.3 * edges);
            if (smear > 0.0) Smear(image, d, smear);
            DrawOccluder(image, centre, u, r, cover, occluder);
            Finish(image, 0.8, 4.0, 700 + seed++);
            // The finger moves fast: a frame period sweeps 20 px (the exposure shorter), its
            // smear said to fade ahead, behind or neither (the side a cut is excused on).
            for (const int faint_end : {0, 1, -1}) {
              const MarkerList markers =
                  detector.Detect(image, MotionOf(edges, truth, d * 20.0, faint_end));
              ++cases;
              const MarkerDetection* m = Near(markers, truth, r);
              if (!m) {
                const RefusedMarker* why = RefusedNear(detector, truth, r);
                EXPECT_NE(why, nullptr);
                if (why) ++refused;
                if (why) ++refused_by_end[faint_end < 0 ? 2 : faint_end];
                continue;
              }
              const std::string what =
                  "edges " + std::to_string(edges) + " smear " + std::to_string(smear) + " side " +
                  std::to_string(side) + " cover " + std::to_string(cover) + " occluder " +
                  std::to_string(occluder) + " faint " + std::to_string(faint_end);
              EXPECT_EQ(m->edges, edges) << what;
              const double error_mm = cv::norm(m->centroid_px - truth) * mm_per_px;
              max_error_mm = std::max(max_error_mm, error_mm);
              EXPECT_LT(error_mm, 1.0) << what;
            }
          }
        }
      }
    }
  }
  std::printf(
      "moving and covered: %d cases, %d refused (faint end none %d, ahead %d, behind %d), the "
      "others within %.3f mm\n",
      cases, refused, refused_by_end[0], refused_by_end[1], refused_by_end[2], max_error_mm);
}

TEST(MarkerOcclusionTest, RefusesBadPatchOptions) {
  auto with = [](auto change) {
    MarkerDetectorOptions options;
    change(options);
    return options;
  };
  EXPECT_THROW(MarkerDetector(with([](auto& o) { o.patch_drop = 0.0; })), std::invalid_argument);
  EXPECT_THROW(MarkerDetector(with([](auto& o) { o.patch_drop = 0.5; })), std::invalid_argument);
  EXPECT_THROW(MarkerDetector(with([](auto& o) { o.max_patch_ratio = 1.0; })),
               std::invalid_argument);
  EXPECT_THROW(MarkerDetector(with([](auto& o) { o.min_patch_rays_fraction = 0.4; })),
               std::invalid_argument);
  EXPECT_THROW(MarkerDetector(with([](auto& o) { o.max_patch_spread = 0.0; })),
               std::invalid_argument);
  EXPECT_THROW(MarkerDetector(with([](auto& o) { o.max_outline_deviation = -1.0; })),
               std::invalid_argument);
}

}  // namespace
}  // namespace teleop::vision
