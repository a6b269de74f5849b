// The calibration on boards of a second renderer: chessboard pairs of the POV-Ray rig
// (tests/data/povray/boards/, scripts/povray_boards.py: the same cameras, area light and
// antialiasing as the marker frames of tests/data/povray/), calibrated as `calibrate` does,
// then the 7 marker frames tracked with that calibration against their truth. Issue 20: the
// calibrated 3D error within 2x of the error with the exact calibration. See
// docs/povray_data.md. Too slow for ASan (scripts/sanitize leaves it out).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <set>
#include <string>
#include <vector>

#include "vision/calibration.h"
#include "vision/image_folder_source.h"
#include "vision/stereo_matcher.h"

namespace teleop::vision {
namespace {

const std::string kDir = std::string(TELEOP_TEST_DATA_DIR) + "/povray";

struct FrameErrors {
  int visible = 0, detected = 0;
  double mean_mm = 0.0, max_mm = 0.0;
};

/// The 3D error of the unoccluded fingertips of the POV-Ray frames tracked with `calibration`.
FrameErrors MeasureFrames(const StereoCalibration& calibration) {
  std::ifstream in(kDir + "/scenes.json");
  const nlohmann::json scenes = nlohmann::json::parse(in);
  ImageFolderSource source(kDir, false);
  StereoTracker tracker(calibration);
  FrameErrors out;
  double sum = 0.0;
  StereoFrame frame;
  while (source.Next(frame) == FrameStatus::kFrame) {
    const nlohmann::json note = scenes.value(std::to_string(frame.index), nlohmann::json::object());
    const std::set<std::string> occluded = note.value("occluded", std::set<std::string>{});
    for (const FingertipObservation& tip : tracker.Process(frame.left, frame.right).fingertips) {
      if (occluded.count(tip.finger)) continue;
      ++out.visible;
      if (!tip.detected) continue;
      const std::array<double, 3>& t = frame.truth->at(tip.finger);
      double sq = 0.0;
      for (int j = 0; j < 3; ++j) sq += std::pow(tip.position_m[j] - t[j], 2);
      const double mm = 1e3 * std::sqrt(sq);
      ++out.detected;
      sum += mm;
      out.max_mm = std::max(out.max_mm, mm);
    }
  }
  out.mean_mm = out.detected > 0 ? sum / out.detected : 0.0;
  return out;
}

/// The board pairs `views` (numbers of boards/left/NNNNNN.png) added to a calibrator of the
/// default board (9x6, 25 mm, as `calibrate`).
StereoCalibrator Boards(const std::vector<int>& views) {
  StereoCalibrator calibrator;
  for (int v : views) {
    char name[16];
    std::snprintf(name, sizeof name, "/%06d.png", v);
    const cv::Mat left = cv::imread(kDir + "/boards/left" + name, cv::IMREAD_GRAYSCALE);
    const cv::Mat right = cv::imread(kDir + "/boards/right" + name, cv::IMREAD_GRAYSCALE);
    EXPECT_TRUE(calibrator.AddPair(left, right).added()) << name;
  }
  return calibrator;
}

std::vector<int> Range(int from, int to, int step = 1) {
  std::vector<int> out;
  for (int i = from; i < to; i += step) out.push_back(i);
  return out;
}

bool Warns(const CalibrationReport& report, const std::string& camera, const std::string& what) {
  for (const std::string& w : report.warnings) {
    if (w.rfind(camera + " camera:", 0) == 0 && w.find(what) != std::string::npos) return true;
  }
  return false;
}

// All 40 pairs, as `calibrate` takes them. Measured (2026-12-24): the model "none" for both
// cameras (the truth: no distortion), RMS 0.054 px, left principal point off by (-0.028,
// -0.064) px, no warning; the frames 0.082 mm mean, 0.120 mm max against 0.050 and 0.118 mm
// with the exact calibration (1.62x). Fewer pairs do not reach 2x (15: 2.8-3.1x, 20:
// 2.6-3.2x, 25: 1.8-2.8x, depending on which; docs/povray_data.md): the principal point's
// noise from the corners' (0.048 px mean), so this guards this one set of boards.
TEST(PovrayCalibration, CalibratedFromTheBoardsWithinTwiceTheExactError) {
  const FrameErrors known = MeasureFrames(LoadCalibration(kDir + "/stereo.yml"));
  ASSERT_EQ(known.visible, 26);
  ASSERT_EQ(known.detected, 26);
  const CalibrationResult solved = Boards(Range(0, 40)).SolveWithReport(0.45);
  for (const CameraReport* camera : {&solved.report.left, &solved.report.right}) {
    EXPECT_EQ(camera->fit.model, DistortionModel::kNone) << camera->camera;
    EXPECT_EQ(camera->corners_reached.size(), 4u) << camera->camera;
  }
  EXPECT_TRUE(solved.report.warnings.empty()) << solved.report.warnings.front();
  EXPECT_LT(solved.calibration.rms, 0.1);
  const FrameErrors calibrated = MeasureFrames(solved.calibration);
  EXPECT_EQ(calibrated.detected, 26);
  EXPECT_LE(calibrated.mean_mm, 2.0 * known.mean_mm)
      << "calibrated " << calibrated.mean_mm << " mm, exact " << known.mean_mm << " mm";
  EXPECT_LE(calibrated.max_mm, 3.0 * known.max_mm);
  // The predicted error, from the jackknife over the views, is the size of the error measured
  // (0.088 mm predicted at 0.45 m; the intrinsics' std devs gave 0.68 mm, 8x).
  EXPECT_EQ(solved.report.predicted_by, "jackknife over 5 groups of views");
  EXPECT_GT(solved.report.predicted_error_mm, 0.5 * calibrated.mean_mm);
  EXPECT_LT(solved.report.predicted_error_mm, 2.0 * calibrated.mean_mm);
  std::cout << "POV-Ray boards (40 pairs): " << calibrated.mean_mm << " mm mean, "
            << calibrated.max_mm << " mm max; exact calibration " << known.mean_mm << " mm, "
            << known.max_mm << " mm; predicted " << solved.report.predicted_error_mm << " mm\n";
}

// Only the boards that nearly face the cameras (every 4th, under 6 deg): both cameras are
// warned that the focal length and principal point are not constrained, and rightly: measured
// 0.455 mm mean (9x the exact calibration's), the left principal point 0.37 px off in y.
TEST(PovrayCalibration, WithoutTheTiltedBoardsBothCamerasAreWarned) {
  const CalibrationResult solved = Boards(Range(0, 40, 4)).SolveWithReport(0.45);
  for (const std::string camera : {"left", "right"}) {
    EXPECT_TRUE(Warns(solved.report, camera, "boards are tilted")) << camera;
    EXPECT_TRUE(Warns(solved.report, camera, "boards turned left or right")) << camera;
    EXPECT_TRUE(Warns(solved.report, camera, "boards turned up or down")) << camera;
  }
  const FrameErrors known = MeasureFrames(LoadCalibration(kDir + "/stereo.yml"));
  const double measured = MeasureFrames(solved.calibration).mean_mm;
  EXPECT_GT(measured, 2.0 * known.mean_mm);
  // The jackknife sees the unconstrained views too: 4.0 mm predicted, against 0.455 measured.
  EXPECT_GT(solved.report.predicted_error_mm, measured);
  std::cout << "POV-Ray frontal boards (10 pairs): " << measured << " mm mean; predicted "
            << solved.report.predicted_error_mm << " mm (" << solved.report.predicted_by << ")\n";
}

}  // namespace
}  // namespace teleop::vision
