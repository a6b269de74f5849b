// Kept apart from accuracy.cpp: vision/calibration.h and vision/synthetic_world.h both
// declare teleop::vision::BoardPose, so no file can include both.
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
