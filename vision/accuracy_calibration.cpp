// Calibration from the rendered boards of the synthetic rig, for the accuracy report.
#include <iostream>

#include "vision/accuracy.h"
#include "vision/calibration.h"

namespace teleop::vision {

StereoCalibration CalibrateFromSyntheticBoards(cv::Size image_size) {
  StereoCalibrator calibrator;
  int k = 0;
  for (const auto& [left, right] : RenderSyntheticBoardPairs(image_size)) {
    const PairResult result = calibrator.AddPair(left, right);
    if (!result.added()) std::cerr << "accuracy: board pair " << k << " skipped: " << result.reason << "\n";
    ++k;
  }
  return calibrator.Solve();
}

}  // namespace teleop::vision
