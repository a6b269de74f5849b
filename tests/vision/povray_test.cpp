// The vision step on images of a second renderer: POV-Ray ray-traced stereo frames
// (tests/data/povray/, made by scripts/povray_stereo.py) with shading, an area light's soft
// shadows, antialiasing, a toe-in rig with the exact calibration, dark clutter polygons off any
// white patch, and two partly occluded markers. See docs/povray_data.md.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <string>

#include "tests/support/stereo_projection.h"
#include "vision/image_folder_source.h"
#include "vision/marker_detector.h"
#include "vision/stereo_matcher.h"

namespace teleop::vision {
namespace {

const std::string kDir = std::string(TELEOP_TEST_DATA_DIR) + "/povray";

// Bounds, mm: measured 0.050 mean and 0.118 max over the 26 unoccluded fingertips of these
// frames (exact calibration, 2026-12-18); the bounds leave about 2.5x for a detector change and
// stay well below the paper's 1 mm mean and 2 mm max. An occluded marker is refused or within
// 1 mm (issue 20); both are refused today.
constexpr double kMeanBoundMm = 0.12, kMaxBoundMm = 0.30, kOccludedBoundMm = 1.0;
// A marker found in an image lies this close to the projection of its finger's truth, px:
// anything else (the clutter hexagon on the wall, the triangle drawn on the hand) was taken.
constexpr double kOnTruthPx = 1.0;

double ErrorMm(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  return 1e3 * std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                         (a[2] - b[2]) * (a[2] - b[2]));
}

using teleop::vision::testing::Project;

/// The fingers scenes.json says are partly covered in each frame.
std::map<int64_t, std::set<std::string>> OccludedFingers() {
  std::ifstream in(kDir + "/scenes.json");
  const nlohmann::json scenes = nlohmann::json::parse(in);
  std::map<int64_t, std::set<std::string>> out;
  for (const auto& [frame, note] : scenes.items()) {
    if (note.contains("occluded"))
      out[std::stoll(frame)] = note["occluded"].get<std::set<std::string>>();
  }
  return out;
}

TEST(PovrayStereo, EveryMarkerFoundWithItsIdentityAndNoClutterTaken) {
  ImageFolderSource source(kDir, false);
  ASSERT_TRUE(source.known_calibration().has_value());
  const StereoCalibration calibration = *source.known_calibration();
  const std::map<int64_t, std::set<std::string>> occluded = OccludedFingers();
  ASSERT_EQ(occluded.size(), 2u);
  StereoTracker tracker(calibration);
  std::map<int, std::string> finger_of_edges;
  for (const FingerMarker& f : tracker.fingers()) finger_of_edges[f.edges] = f.finger;

  StereoFrame frame;
  int frames = 0, measured = 0, occluded_seen = 0;
  double sum_mm = 0.0, max_mm = 0.0;
  while (source.Next(frame) == FrameStatus::kFrame) {
    ++frames;
    ASSERT_TRUE(frame.truth.has_value()) << "frame " << frame.index;
    const std::map<std::string, std::array<double, 3>>& truth = *frame.truth;
    const StereoResult result = tracker.Process(frame.left, frame.right);
    ASSERT_TRUE(result.ok()) << result.reason;
    const auto covered = occluded.find(frame.index);
    for (const FingertipObservation& tip : result.fingertips) {
      const bool is_occluded = covered != occluded.end() && covered->second.count(tip.finger);
      const std::string where = "frame " + std::to_string(frame.index) + " " + tip.finger;
      if (is_occluded) {
        ++occluded_seen;
        if (tip.detected) {
          EXPECT_LE(ErrorMm(tip.position_m, truth.at(tip.finger)), kOccludedBoundMm) << where;
        }
        continue;
      }
      EXPECT_TRUE(tip.detected) << where;
      if (!tip.detected) continue;
      const double error_mm = ErrorMm(tip.position_m, truth.at(tip.finger));
      EXPECT_LE(error_mm, kMaxBoundMm) << where;
      sum_mm += error_mm;
      max_mm = std::max(max_mm, error_mm);
      ++measured;
    }
    // Identity and clutter: each marker of each image sits on its own finger's truth.
    for (int camera = 0; camera < 2; ++camera) {
      for (const MarkerDetection& m : camera == 0 ? result.left_markers : result.right_markers) {
        const std::string where = "frame " + std::to_string(frame.index) + " camera " +
                                  std::to_string(camera) + " " + std::to_string(m.edges) +
                                  "-gon at " + std::to_string(m.centroid_px.x) + "," +
                                  std::to_string(m.centroid_px.y);
        ASSERT_TRUE(finger_of_edges.count(m.edges)) << where;
        const cv::Point2d expected =
            Project(calibration, camera, truth.at(finger_of_edges.at(m.edges)));
        EXPECT_LE(cv::norm(m.centroid_px - expected), kOnTruthPx) << where;
      }
    }
  }
  EXPECT_EQ(frames, 7);
  EXPECT_EQ(occluded_seen, 2);
  ASSERT_GT(measured, 0);
  std::cout << "POV-Ray frames: " << measured << " fingertips, " << sum_mm / measured
            << " mm mean, " << max_mm << " mm max\n";
  EXPECT_LE(sum_mm / measured, kMeanBoundMm);
}

// The same frames as a sequence (their stamps, 30 Hz): the image tracks give each finger's
// motion, so a candidate near a moving finger may be taken for a smear. The partly covered
// markers (frame 5's index, frame 6's thumb under the index's patch) must still be refused or
// within 1 mm, the others found as before: a cover is not a smear.
TEST(PovrayStereo, AsATrackedSequenceACoveredMarkerIsNotTakenForASmear) {
  ImageFolderSource source(kDir, false);
  const StereoCalibration calibration = *source.known_calibration();
  const std::map<int64_t, std::set<std::string>> occluded = OccludedFingers();
  StereoTracker tracker(calibration);
  // Full frames: the poses jump between these frames (tens of px), past what windows follow.
  WindowOptions full;
  full.enabled = false;
  tracker.SetWindowOptions(full);
  StereoFrame frame;
  int frames = 0, occluded_seen = 0;
  double max_mm = 0.0, thumb_sweep_px = 0.0;
  while (source.Next(frame) == FrameStatus::kFrame) {
    ++frames;
    const std::vector<MarkerMotion> motions =
        tracker.left_search().tracks().Motions(frame.stamp_ns);
    const StereoResult result = tracker.Process(frame);
    ASSERT_TRUE(result.ok()) << result.reason;
    const auto covered = occluded.find(frame.index);
    for (const FingertipObservation& tip : result.fingertips) {
      const std::string where = "frame " + std::to_string(frame.index) + " " + tip.finger;
      const bool is_occluded = covered != occluded.end() && covered->second.count(tip.finger);
      if (is_occluded) ++occluded_seen;
      if (!is_occluded) {
        EXPECT_TRUE(tip.detected) << where;
      }
      if (!tip.detected) continue;
      const double error_mm = ErrorMm(tip.position_m, frame.truth->at(tip.finger));
      EXPECT_LE(error_mm, is_occluded ? kOccludedBoundMm : kMaxBoundMm) << where;
      if (!is_occluded) max_mm = std::max(max_mm, error_mm);
    }
    for (const MarkerMotion& m : motions) {
      if (m.edges == 3 && frame.index == 6) thumb_sweep_px = cv::norm(m.sweep_px);
    }
  }
  EXPECT_EQ(frames, 7);
  EXPECT_EQ(occluded_seen, 2);
  // The thumb jumps between these poses: its track calls it fast (a smear model applies).
  EXPECT_GT(thumb_sweep_px, kMinSweepPx);
  std::cout << "POV-Ray frames tracked: " << max_mm << " mm max, frame 6's thumb sweeps "
            << thumb_sweep_px << " px\n";
}

// Frame 6's thumb, half under the index's white patch, given the fastest motion a finger could
// have (20 px a frame period) along the line to the index (where the cover cuts it, as a smear
// would), away from it, and across: a cover is not a smear, so it is refused or on its truth.
TEST(PovrayStereo, TheCoveredThumbIsNotTakenForASmearWhateverItsMotion) {
  ImageFolderSource source(kDir, false);
  const StereoCalibration calibration = *source.known_calibration();
  StereoFrame frame;
  while (source.Next(frame) == FrameStatus::kFrame && frame.index != 6) {
  }
  ASSERT_EQ(frame.index, 6);
  MarkerDetector detector;
  int refused = 0;
  for (int camera = 0; camera < 2; ++camera) {
    const cv::Point2d thumb = Project(calibration, camera, frame.truth->at("thumb"));
    const cv::Point2d index = Project(calibration, camera, frame.truth->at("index"));
    const cv::Point2d toward = (index - thumb) / cv::norm(index - thumb);
    for (const cv::Point2d d : {toward, -toward, cv::Point2d(-toward.y, toward.x)}) {
      for (const int faint_end : {0, 1, -1}) {  // the smear fading ahead, behind, neither
        const std::vector<MarkerMotion> motion{{3, thumb, d * 20.0, faint_end}};
        for (const MarkerDetection& m :
             detector.Detect(camera == 0 ? frame.left : frame.right, motion)) {
          if (m.edges == 3) {
            EXPECT_LE(cv::norm(m.centroid_px - thumb), kOnTruthPx)
                << "camera " << camera << " d " << d << " toward " << toward << " faint "
                << faint_end;
          }
        }
        for (const RefusedMarker& r : detector.refused())
          refused += cv::norm(r.centre_px - thumb) < 10.0;
      }
    }
  }
  std::cout << "frame 6's covered thumb with a fast motion given: refused " << refused
            << " of 18\n";
}

// The default coarse pass (coarse_factor 4) once missed the ring's hexagon in right/000000.png
// and right/000005.png (at 313.5, 190.4, 18 px across its vertices): its coarse blob touched,
// across a corner, the dark shadow below its patch's thin lower rim, and the merged region (down
// to the image border) was dropped. The coarse blobs are 4-connected now: every unoccluded marker
// is found in both (frame 5 covers the index), at the place coarse_factor 2 finds it, and with the
// image moved by a pixel.
TEST(PovrayStereo, CoarseFactorFourFindsEveryMarkerPlacement) {
  const auto found = [](const cv::Mat& image, MarkerDetectorOptions options) {
    MarkerDetector detector(options);
    std::map<int, cv::Point2d> at;
    for (const MarkerDetection& m : detector.Detect(image)) at[m.edges] = m.centroid_px;
    return at;
  };
  MarkerDetectorOptions factor_two;
  factor_two.coarse_factor = 2;
  for (const auto& [name, edges] :
       {std::pair<std::string, std::set<int>>{"000000", {3, 4, 5, 6}}, {"000005", {3, 5, 6}}}) {
    const cv::Mat right = cv::imread(kDir + "/right/" + name + ".png", cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(right.empty()) << name;
    cv::Mat shifted;
    cv::warpAffine(right, shifted, cv::Mat(cv::Matx23d(1, 0, 1, 0, 1, 1)), right.size());
    const std::map<int, cv::Point2d> four = found(right, {}), two = found(right, factor_two);
    std::set<int> four_edges, shifted_edges;
    for (const auto& [e, p] : four) four_edges.insert(e);
    for (const auto& [e, p] : found(shifted, {})) shifted_edges.insert(e);
    EXPECT_EQ(four_edges, edges) << name;
    EXPECT_EQ(shifted_edges, edges) << name;
    ASSERT_TRUE(four.count(6)) << name;
    EXPECT_NEAR(four.at(6).x, 313.5, 0.5) << name;
    EXPECT_NEAR(four.at(6).y, 190.4, 0.5) << name;
    for (const auto& [e, p] : four) {
      ASSERT_TRUE(two.count(e)) << name << " " << e;
      EXPECT_LT(cv::norm(p - two.at(e)), 0.05) << name << " " << e;
    }
  }
}

}  // namespace
}  // namespace teleop::vision
