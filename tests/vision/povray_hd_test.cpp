// The halved refinement (a marker over kHalveAbovePx across is refined on a 2x2 mean) on another
// renderer's images: POV-Ray frames 0, 4 and 6 of tests/data/povray at 1920x1080 with three
// times the focal lengths (tests/data/povray/hd/, `scripts/povray_stereo.py --hd`), so the
// polygons are 50-70 px across. See docs/povray_data.md.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <string>

#include "tests/support/stereo_projection.h"
#include "vision/image_folder_source.h"
#include "vision/marker_detector.h"
#include "vision/stereo_matcher.h"

namespace teleop::vision {
namespace {

const std::string kDir = std::string(TELEOP_TEST_DATA_DIR) + "/povray/hd";

// Issue 20: every unoccluded marker within 1 mm; the covered one refused (or within 1 mm).
constexpr double kBoundMm = 1.0;
// A marker lies this close to its finger's projected truth, px (1 px at 640x480, times 3).
constexpr double kOnTruthPx = 3.0;

using teleop::vision::testing::Project;

double WidthPx(const MarkerDetection& m) {
  const cv::Rect box = cv::boundingRect(m.outline);
  return std::max(box.width, box.height);
}

TEST(PovrayHd, LargeMarkersFoundWithTheirIdentityAndTheCoveredThumbRefused) {
  std::ifstream in(kDir + "/scenes.json");
  const nlohmann::json scenes = nlohmann::json::parse(in);
  ImageFolderSource source(kDir, false);
  ASSERT_TRUE(source.known_calibration().has_value());
  const StereoCalibration calibration = *source.known_calibration();
  ASSERT_EQ(calibration.image_size, cv::Size(1920, 1080));
  StereoTracker tracker(calibration);
  std::map<int, std::string> finger_of_edges;
  for (const FingerMarker& f : tracker.fingers()) finger_of_edges[f.edges] = f.finger;
  StereoFrame frame;
  int frames = 0, measured = 0, covered = 0;
  double sum_mm = 0.0, max_mm = 0.0, min_width_px = 1e9;
  while (source.Next(frame) == FrameStatus::kFrame) {
    ++frames;
    const nlohmann::json note = scenes.value(std::to_string(frame.index), nlohmann::json::object());
    const std::set<std::string> occluded = note.value("occluded", std::set<std::string>{});
    const StereoResult result = tracker.Process(frame.left, frame.right);
    ASSERT_TRUE(result.ok()) << result.reason;
    for (const FingertipObservation& tip : result.fingertips) {
      const std::string where = "frame " + std::to_string(frame.index) + " " + tip.finger;
      const std::array<double, 3>& t = frame.truth->at(tip.finger);
      const double mm = 1e3 * std::hypot(tip.position_m[0] - t[0], tip.position_m[1] - t[1],
                                         tip.position_m[2] - t[2]);
      if (occluded.count(tip.finger)) {
        ++covered;
        EXPECT_FALSE(tip.detected && mm > kBoundMm) << where << ": " << mm << " mm";
        // Refused as occluded in both images (measured), not merely missed.
        for (int camera = 0; camera < 2; ++camera) {
          const cv::Point2d at = Project(calibration, camera, t);
          const std::vector<RefusedMarker>& refused =
              camera == 0 ? result.left_refused : result.right_refused;
          EXPECT_TRUE(std::any_of(refused.begin(), refused.end(),
                                  [&](const RefusedMarker& r) {
                                    return r.reason == MarkerRefusal::kOccluded &&
                                           cv::norm(r.centre_px - at) < 30.0;
                                  }))
              << where << " camera " << camera;
        }
        continue;
      }
      EXPECT_TRUE(tip.detected) << where;
      if (!tip.detected) continue;
      EXPECT_LE(mm, kBoundMm) << where;
      sum_mm += mm;
      max_mm = std::max(max_mm, mm);
      ++measured;
    }
    for (int camera = 0; camera < 2; ++camera) {
      for (const MarkerDetection& m : camera == 0 ? result.left_markers : result.right_markers) {
        ASSERT_TRUE(finger_of_edges.count(m.edges));
        const std::string& finger = finger_of_edges.at(m.edges);
        const cv::Point2d expected = Project(calibration, camera, frame.truth->at(finger));
        EXPECT_LE(cv::norm(m.centroid_px - expected), kOnTruthPx)
            << "frame " << frame.index << " camera " << camera << " " << finger;
        min_width_px = std::min(min_width_px, WidthPx(m));
      }
    }
  }
  EXPECT_EQ(frames, 3);
  EXPECT_EQ(measured, 11);
  EXPECT_EQ(covered, 1);
  // Every marker found went through the halved refinement.
  EXPECT_GE(min_width_px, kHalveAbovePx);
  std::cout << "POV-Ray 1920x1080: " << measured << " fingertips, "
            << sum_mm / std::max(1, measured) << " mm mean, " << max_mm
            << " mm max; narrowest marker " << min_width_px << " px\n";
}

}  // namespace
}  // namespace teleop::vision
