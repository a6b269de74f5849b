#include <gtest/gtest.h>

#include <cstdlib>
#include <iostream>

#include "vision/accuracy.h"
#include "vision/stereo_matcher.h"
#include "vision/synthetic_rig.h"
#include "vision/synthetic_source.h"

namespace teleop::vision {
namespace {

void Print(const char* name, const TrackingFigures& f) {
  std::cout << name << ": detected " << f.markers_detected << "/" << f.markers_visible << " ("
            << 100.0 * f.detection_rate << " %), identity errors " << f.identity_errors << ", mean "
            << f.mean_mm << " mm, p95 " << f.p95_mm << " mm, max " << f.max_mm << " mm\n";
  for (const auto& [finger, e] : f.fingers)
    std::cout << "   " << finger << " " << e.detected << "/" << e.visible << " max " << e.max_mm
              << " at " << e.worst_frame << "\n";
}

TEST(FastMotionExperiment, Report) {
  if (!std::getenv("H20B_EXPERIMENT")) GTEST_SKIP();
  const FastMotionReport r = MeasureFastMotion({1280, 720}, 0.005);
  Print("synced", r.synced);
  Print("skewed", r.skewed);
  Print("uncorrected", r.skewed_uncorrected);
}

}  // namespace
}  // namespace teleop::vision
namespace teleop::vision {
TEST(FastMotionExperiment, Frames) {
  if (!std::getenv("H20B_EXPERIMENT")) GTEST_SKIP();
  SyntheticTiming timing;
  timing.skew_s = 0.005;
  SyntheticSource source("fast-pinch", false, {1280, 720}, {}, timing);
  StereoTracker tracker(SyntheticRigCalibration({1280, 720}));
  StereoFrame frame;
  for (int i = 0; i < 60; ++i) {
    source.Next(frame);
    const StereoResult r = tracker.Process(frame);
    if (i < 22 || i > 58) continue;
    for (const auto& tip : r.fingertips) {
      if (tip.finger != "index" && tip.finger != "thumb") continue;
      const auto& t = frame.truth->at(tip.finger);
      double e = 0;
      for (int k = 0; k < 3; ++k) e += (tip.position_m[k] - t[k]) * (tip.position_m[k] - t[k]);
      std::cout << i << " " << tip.finger << " det " << tip.detected << " err_mm "
                << 1e3 * std::sqrt(e) << " epi " << tip.epipolar_px << " L " << tip.left_px[0]
                << "," << tip.left_px[1] << " nL " << r.left_markers.size() << " nR "
                << r.right_markers.size() << "\n";
    }
  }
}
}  // namespace teleop::vision
