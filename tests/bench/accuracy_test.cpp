#include "vision/accuracy.h"

#include <gtest/gtest.h>

#include "vision/synthetic_rig.h"

namespace teleop::vision {
namespace {

// A short run of the `bench --accuracy` flow: calibration from the rendered boards
// (real corner detection), 30 frames of demo (idle, press, pinch) spread over the
// play, tracked with that calibration and scored against the renderer's truth.
TEST(Accuracy, ShortRunMeetsTargetsWithBoardCalibration) {
  AccuracyOptions options;
  options.frames_per_scenario = 30;
  const StereoCalibration calibration =
      CalibrateFromSyntheticBoards(options.image_size).calibration;
  EXPECT_GE(calibration.pairs_used, 15);
  EXPECT_LT(calibration.rms, 0.5);
  const TrackingFigures figures = MeasureTracking(calibration, options);
  EXPECT_EQ(figures.frames, 30);
  EXPECT_GE(figures.markers_visible, 100);
  EXPECT_LE(figures.mean_mm, 0.3);
  EXPECT_LE(figures.max_mm, 1.0);
  EXPECT_EQ(figures.identity_errors, 0);
  EXPECT_EQ(figures.false_detections, 0);
  EXPECT_GE(figures.detection_rate, 0.99);
  EXPECT_NEAR(figures.mean_depth_m, 0.5, 0.1);
}

// The scorer sees a wrong calibration: a rig with its baseline scaled by 1.1 puts every
// fingertip ~10% too far, far beyond the accuracy target.
TEST(Accuracy, WrongCalibrationIsCaught) {
  AccuracyOptions options;
  options.scenarios = {"button-press"};
  options.frames_per_scenario = 4;
  StereoCalibration calibration = SyntheticRigCalibration(options.image_size);
  calibration.T = calibration.T * 1.1;
  const TrackingFigures figures = MeasureTracking(calibration, options);
  EXPECT_GT(figures.mean_mm, 10.0);
}

}  // namespace
}  // namespace teleop::vision
