#include "mapping/palm_motion.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <string>

namespace teleop::mapping {
namespace {

using Tips = std::map<std::string, Eigen::Vector3d>;

constexpr int64_t kFrameNs = 33'333'333;  // 30 fps

Tips Hand() {
  return {{"thumb", {0.05, 0.02, 0.50}},
          {"index", {0.08, -0.03, 0.49}},
          {"middle", {0.10, -0.02, 0.50}},
          {"ring", {0.12, -0.01, 0.51}}};
}

Tips Shifted(Tips tips, const Eigen::Vector3d& by) {
  for (auto& [finger, p] : tips) p += by;
  return tips;
}

TEST(PalmMotion, FingerMotionAloneIsNotPalmMotion) {
  PalmMotionDetector detector;
  detector.Reset(Hand());
  // A press: the index 25 mm along -z, the others still.
  Tips press = Hand();
  press["index"] += Eigen::Vector3d(0, 0, -0.025);
  PalmMotion verdict = detector.Update(0, press);
  EXPECT_FALSE(verdict.moved);
  EXPECT_EQ(verdict.fingers, 4);
  EXPECT_NEAR(verdict.shift_m, 0.0, 1e-12);  // the still fingers did not move along the mean
  // A pinch: thumb and index 20 mm toward each other.
  Tips pinch = Hand();
  const Eigen::Vector3d closing = (pinch["index"] - pinch["thumb"]).normalized() * 0.02;
  pinch["thumb"] += closing;
  pinch["index"] -= closing;
  verdict = detector.Update(kFrameNs, pinch);
  EXPECT_FALSE(verdict.moved);
}

TEST(PalmMotion, WholeHandTranslationBeyondTheThresholdIsDetected) {
  // 0.1 m/s along +x at 30 fps: frame k is k * 3.333 mm away; the 15 mm threshold is crossed
  // at frame 5 (16.7 mm), not at frame 4 (13.3 mm).
  PalmMotionDetector detector;
  detector.Reset(Hand());
  for (int k = 0; k <= 6; ++k) {
    const double shift = 0.1 * k / 30.0;
    const PalmMotion verdict = detector.Update(k * kFrameNs, Shifted(Hand(), {shift, 0, 0}));
    SCOPED_TRACE(k);
    EXPECT_EQ(verdict.moved, k >= 5);
    if (k > 0) {
      EXPECT_NEAR(verdict.shift_m, shift, 1e-12);
      EXPECT_NEAR(verdict.speed_mps, 0.1 * 1e9 / 30.0 / kFrameNs, 1e-9);
    }
    EXPECT_FALSE(verdict.clutch);  // warning only by default
  }
}

TEST(PalmMotion, AFingerMovingDuringAHandShiftStillCounts) {
  PalmMotionDetector detector;
  detector.Reset(Hand());
  Tips tips = Shifted(Hand(), {0, 0.02, 0});
  tips["index"] += Eigen::Vector3d(0, 0.01, 0);  // 30 mm for the index, 20 mm for the others
  const PalmMotion verdict = detector.Update(0, tips);
  EXPECT_TRUE(verdict.moved);
  // Mean displacement (0, 0.0225, 0): the smallest tip displacement along it is 20 mm.
  EXPECT_NEAR(verdict.shift_m, 0.02, 1e-12);
}

TEST(PalmMotion, TooFewFingersGiveNoVerdict) {
  PalmMotionDetector detector;
  detector.Reset(Hand());
  const Tips two = {{"thumb", Hand()["thumb"] + Eigen::Vector3d(0.05, 0, 0)},
                    {"index", Hand()["index"] + Eigen::Vector3d(0.05, 0, 0)}};
  const PalmMotion verdict = detector.Update(0, two);
  EXPECT_EQ(verdict.fingers, 2);
  EXPECT_FALSE(verdict.moved);
}

TEST(PalmMotion, AutoClutchHoldsUntilTheHandSettlesThenReanchors) {
  PalmMotionOptions options;
  options.auto_clutch = true;
  PalmMotionDetector detector(options);
  detector.Reset(Hand());
  // Frames 0-9: moving at 0.3 m/s along -y (10 mm a frame); then still from frame 9 on.
  int64_t stamp = 0;
  for (int k = 0; k < 10; ++k, stamp += kFrameNs) {
    const PalmMotion verdict = detector.Update(stamp, Shifted(Hand(), {0, -0.01 * k, 0}));
    EXPECT_EQ(verdict.clutch, k >= 2) << k;  // 20 mm from frame 2 on
    EXPECT_FALSE(verdict.reanchor);
  }
  // Still at -90 mm from frame 9: slow from frame 10 (speed 0); settled once 0.5 s has passed
  // since: 15 frames are 0.49999 s, so at frame 10 + 16 = 26.
  const Tips there = Shifted(Hand(), {0, -0.09, 0});
  int reanchored_at = -1;
  for (int k = 10; k < 30; ++k, stamp += kFrameNs) {
    const PalmMotion verdict = detector.Update(stamp, there);
    if (verdict.reanchor) {
      reanchored_at = k;
      EXPECT_FALSE(verdict.clutch);
    } else if (reanchored_at < 0) {
      EXPECT_TRUE(verdict.clutch) << k;
    } else {
      EXPECT_FALSE(verdict.moved) << k;  // the new place is the reference
      EXPECT_FALSE(verdict.clutch) << k;
    }
  }
  EXPECT_EQ(reanchored_at, 26);
}

TEST(PalmMotion, BadOptionsAreRefused) {
  PalmMotionOptions bad;
  bad.threshold_m = 0.0;
  EXPECT_THROW(PalmMotionDetector{bad}, std::invalid_argument);
  bad = {};
  bad.settle_speed_mps = -1.0;
  EXPECT_THROW(PalmMotionDetector{bad}, std::invalid_argument);
  bad = {};
  bad.min_fingers = 0;
  EXPECT_THROW(PalmMotionDetector{bad}, std::invalid_argument);
  bad = {};
  bad.settle_ns = -1;
  EXPECT_THROW(PalmMotionDetector{bad}, std::invalid_argument);
}

}  // namespace
}  // namespace teleop::mapping
