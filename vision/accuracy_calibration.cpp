// Calibration from the rendered boards of the synthetic rig, for the accuracy report.
#include <iostream>

#include "vision/accuracy.h"
#include "vision/calibration.h"
#include "vision/synthetic_source.h"
#include "vision/synthetic_world.h"

namespace teleop::vision {

namespace {

void Add(StereoCalibrator& calibrator, const cv::Mat& left, const cv::Mat& right, int64_t frame) {
  const PairResult result = calibrator.AddPair(left, right);
  if (!result.added())
    std::cerr << "accuracy: board frame " << frame << " skipped: " << result.reason << "\n";
}

}  // namespace

CalibrationResult CalibrateFromSyntheticBoards(cv::Size image_size, int every_nth_frame) {
  StereoCalibrator calibrator;
  if (every_nth_frame <= 0) {
    int k = 0;
    for (const auto& [left, right] : RenderSyntheticBoardPairs(image_size))
      Add(calibrator, left, right, SyntheticBoardFrame(k++));
    return calibrator.SolveWithReport();
  }
  const SyntheticSource boards("calibration", false, image_size);
  StereoFrame frame;
  for (int64_t i = 0; i < boards.frames(); ++i) {
    bool held = false;
    for (int k = 0; k < kSyntheticBoardPairs; ++k) held = held || SyntheticBoardFrame(k) == i;
    if (!held && i % every_nth_frame != 0) continue;
    boards.Render(i, frame);
    Add(calibrator, frame.left, frame.right, i);
  }
  return calibrator.SolveWithReport();
}

}  // namespace teleop::vision
