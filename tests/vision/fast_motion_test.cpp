#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <stdexcept>

#include "vision/marker_detector.h"
#include "vision/stereo_matcher.h"
#include "vision/synthetic_rig.h"
#include "vision/synthetic_source.h"
#include "vision/synthetic_world.h"

namespace teleop::vision {
namespace {

const cv::Size kSize{1280, 720};

/// The distorted left-image projection of `p` (camera frame, m) through the exact rig.
cv::Point2d ProjectLeft(const StereoCalibration& c, const cv::Vec3d& p) {
  std::vector<cv::Point3d> in{{p[0], p[1], p[2]}};
  std::vector<cv::Point2d> out;
  cv::projectPoints(in, cv::Mat::zeros(3, 1, CV_64F), cv::Mat::zeros(3, 1, CV_64F), c.M1, c.D1,
                    out);
  return out[0];
}

const MarkerPose& MarkerOf(const SyntheticScene& scene, const std::string& finger) {
  for (const MarkerPose& m : scene.markers) {
    if (m.finger == finger) return m;
  }
  throw std::logic_error("no marker for " + finger);
}

double ErrorMm(const FingertipObservation& tip, const std::array<double, 3>& truth) {
  double sum = 0.0;
  for (int k = 0; k < 3; ++k)
    sum += (tip.position_m[k] - truth[k]) * (tip.position_m[k] - truth[k]);
  return 1e3 * std::sqrt(sum);
}

/// Tracking of frames [first, last] of `scenario` by one tracker: the share of fingertips
/// detected and the largest 3D error (mm) against the scene's truth.
struct RunFigures {
  int visible = 0, detected = 0, wrong_identity = 0;
  double max_mm = 0.0;
  double rate() const { return visible ? static_cast<double>(detected) / visible : 0.0; }
};

/// Renders frames [first, last] once and tracks them with the skew carried across and,
/// when `uncorrected` is given, as if the cameras had exposed together.
RunFigures Track(const std::string& scenario, double skew_s, int first, int last,
                 RunFigures* uncorrected = nullptr, double exposure_s = -1.0,
                 cv::Size size = kSize) {
  SyntheticTiming timing;
  timing.skew_s = skew_s;
  timing.exposure_s = exposure_s;
  timing.exposure_samples = 8;
  const SyntheticSource source(scenario, false, size, {}, timing);
  StereoTracker carried(*source.known_calibration()), together(*source.known_calibration());
  RunFigures figures;
  StereoFrame frame;
  for (int i = first; i <= last; ++i) {
    source.Render(i, frame);
    const auto score = [&](const StereoResult& result, RunFigures& into) {
      for (const FingertipObservation& tip : result.fingertips) {
        ++into.visible;
        if (!tip.detected) continue;
        ++into.detected;
        const double error = ErrorMm(tip, frame.truth->at(tip.finger));
        into.max_mm = std::max(into.max_mm, error);
        for (const auto& [other, xyz] : *frame.truth) {
          if (other != tip.finger && ErrorMm(tip, xyz) < error) ++into.wrong_identity;
        }
      }
    };
    score(carried.Process(frame), figures);
    if (uncorrected) {
      StereoFrame seen = frame;
      seen.skew_ns = 0;
      score(together.Process(seen), *uncorrected);
    }
  }
  return figures;
}

// Frames of fast-pinch's first closure and return (it starts at frame 24), with three
// still frames before it that start the image tracks.
constexpr int kFirst = 21, kLast = 40;

TEST(FastScenarios, AreListedAndRunAtSixtyHertz) {
  const std::vector<std::string> names = SyntheticScenarioNames();
  for (const char* name : {"fast-tap", "fast-pinch"}) {
    EXPECT_NE(std::find(names.begin(), names.end(), name), names.end()) << name;
    EXPECT_DOUBLE_EQ(SyntheticScenarioFps(name), 60.0);
    EXPECT_EQ(SyntheticScenarioFrames(name), 84);
  }
  EXPECT_DOUBLE_EQ(SyntheticScenarioFps("button-press"), 30.0);
}

TEST(FastScenarios, MoveAtNormalHumanSpeed) {
  // Fingertip speeds from the scene itself, 1 ms apart: the tap reaches ~0.5 m/s, the
  // pinch ~0.65 m/s (the 0.3-1.0 m/s), both still at the start.
  for (const auto& [scenario, finger, low, high] :
       {std::tuple{"fast-tap", "index", 0.4, 0.7}, std::tuple{"fast-pinch", "index", 0.5, 1.0}}) {
    double fastest = 0.0, start = 0.0;
    for (double t = 0.0; t < 84 / 60.0; t += 0.001) {
      const cv::Vec3d a = MarkerOf(SyntheticSceneAtTime(scenario, t), finger).center_m;
      const cv::Vec3d b = MarkerOf(SyntheticSceneAtTime(scenario, t + 0.001), finger).center_m;
      const double speed = cv::norm(b - a) / 0.001;
      fastest = std::max(fastest, speed);
      if (t < 0.3) start = std::max(start, speed);
    }
    EXPECT_GT(fastest, low) << scenario;
    EXPECT_LT(fastest, high) << scenario;
    EXPECT_LT(start, 0.05) << scenario;  // only the tremor while the mapping initializes
  }
}

TEST(FastScenarios, SceneAtTimeEqualsTheFrameAtWholeFrames) {
  for (int i : {0, 30, 57}) {
    const SyntheticScene a = SyntheticSceneAt("fast-tap", i),
                         b = SyntheticSceneAtTime("fast-tap", i / 60.0);
    ASSERT_EQ(a.markers.size(), b.markers.size());
    for (size_t k = 0; k < a.markers.size(); ++k)
      EXPECT_LT(cv::norm(a.markers[k].center_m - b.markers[k].center_m), 1e-12);
  }
}

TEST(FastScenarios, ASmearedMarkerIsFoundAtItsMidExposureCentre) {
  // The default 8 ms exposure of fast-pinch's fastest frame: the index marker moves ~8 px
  // while the shutter is open (measured on the scene's projection, not on the image).
  const StereoCalibration rig = SyntheticRigCalibration(kSize);
  const SyntheticSource source("fast-pinch", false, kSize);
  int fastest = 0;
  double smear_px = 0.0;
  for (int i = 24; i < 40; ++i) {
    const double t = i / 60.0;
    const double px = cv::norm(
        ProjectLeft(rig,
                    MarkerOf(SyntheticSceneAtTime("fast-pinch", t + 0.004), "index").center_m) -
        ProjectLeft(rig,
                    MarkerOf(SyntheticSceneAtTime("fast-pinch", t - 0.004), "index").center_m));
    if (px > smear_px) {
      smear_px = px;
      fastest = i;
    }
  }
  ASSERT_GT(smear_px, 7.0);
  ASSERT_LT(smear_px, 14.0);
  StereoFrame frame;
  source.Render(fastest, frame);
  MarkerDetector detector;
  const MarkerList markers = detector.Detect(frame.left);
  const cv::Point2d centre =
      ProjectLeft(rig, MarkerOf(SyntheticSceneAt("fast-pinch", fastest), "index").center_m);
  int found = 0;
  for (const MarkerDetection& m : markers) {
    if (cv::norm(m.centroid_px - centre) > 10.0) continue;
    ++found;
    EXPECT_EQ(m.edges, 4);  // the index's square, whatever the smear
    EXPECT_LT(cv::norm(m.centroid_px - centre), 1.0) << "smear " << smear_px << " px";
  }
  EXPECT_EQ(found, 1);
  EXPECT_EQ(markers.size(), 4u);
}

TEST(FastScenarios, SynchronisedBlurredPinchMeetsTheBounds) {
  const RunFigures f = Track("fast-pinch", 0.0, kFirst, kLast);
  EXPECT_GE(f.rate(), 0.98);
  EXPECT_EQ(f.wrong_identity, 0);
  EXPECT_LE(f.max_mm, 1.0);
}

TEST(FastScenarios, LongExposureSmearsAreFoundAlongTheFingersMotion) {
  // 12 and 16 ms smear fast-pinch's index square by up to ~12 and ~16 px (half its 30 px
  // size) and the thumb's triangle by up to ~9 px: refused as occluded without the fingers'
  // tracked motions, found with them. Frames of the first closure (tracks started on the three
  // still frames before it). Max error measured 0.175 and 0.282 mm (0.481 and 0.662 mm while
  // a smeared marker's white level kept the slope its greyed ring gave it).
  for (const double exposure_s : {0.012, 0.016}) {
    const RunFigures pinch = Track("fast-pinch", 0.0, kFirst, kLast - 4, nullptr, exposure_s);
    EXPECT_GE(pinch.rate(), 0.98) << exposure_s;
    EXPECT_EQ(pinch.wrong_identity, 0) << exposure_s;
    EXPECT_LE(pinch.max_mm, 0.4) << exposure_s;
  }
  // The tap moves mostly in depth: its smears stay under ~7 px even at 20 ms.
  const RunFigures tap = Track("fast-tap", 0.0, kFirst, kFirst + 5, nullptr, 0.020);
  EXPECT_GE(tap.rate(), 0.98);
  EXPECT_EQ(tap.wrong_identity, 0);
  EXPECT_LE(tap.max_mm, 1.0);
}

TEST(FastScenarios, TwentyMillisecondSmearsAreFoundOrLostNeverWrong) {
  // At 20 ms (longer than the 16.7 ms frame period) the pinch's index square is smeared ~20 px,
  // two thirds of its size: its patch is greyed and its contrast too low for the plain tests,
  // so it is judged with its darkest decile as black and only as a smear of the index's
  // motion. A finger speeding up or stopping within the exposure (a stroke's start, the
  // pinch closing on the thumb) leaves a smear that fades into its patch on one side only,
  // the side its track says (MarkerMotion::faint_end): there a one-sided cut is excused. A
  // finger one camera found where the other's track was still is looked for again there with
  // the motion the first saw (WindowedDetector::LookAgain). At 1280x720 a few are still lost
  // (index squares greyed below the wall; faint thumbs whose outline is over tolerance).
  // Measured 98.4 % on these frames (93.8 % before the faint ends and the second look, 79.7 %
  // before the faint smears), 98.8 % over the whole play (98.5 % at 16 instants an exposure;
  // 97.3 % before). What is reported keeps its identity and the 1 mm bound (0.459 mm).
  const RunFigures pinch = Track("fast-pinch", 0.0, kFirst, kLast - 4, nullptr, 0.020);
  EXPECT_GE(pinch.rate(), 0.98);
  EXPECT_EQ(pinch.wrong_identity, 0);
  EXPECT_LE(pinch.max_mm, 1.0);
}

TEST(FastScenarios, AStrokesFirstFrameIsFoundWithTheOtherCamerasMotion) {
  // Frame 25 of fast-pinch at 20 ms: the thumb starts its stroke; the left camera's track saw
  // it still at frame 24, so no motion explains its smear there, while the right camera finds
  // it. The second look with the right camera's motion finds it in the left image too (lost
  // without it: 23 of 24 fingertips on frames 21-25).
  const RunFigures pinch = Track("fast-pinch", 0.0, kFirst, 25, nullptr, 0.020);
  EXPECT_EQ(pinch.detected, pinch.visible);
  EXPECT_EQ(pinch.wrong_identity, 0);
  EXPECT_LE(pinch.max_mm, 1.0);
}

TEST(FastScenarios, TwentyMillisecondSmearsMeetTheBoundsAtVga) {
  // The same smears at 640x480 (the markers half the size, the smears ~10 px): 98.8 % of the
  // pinch on its first closure and return (90.0 % before the faint smears), max 0.562 mm;
  // the tap 100 %.
  const cv::Size vga(640, 480);
  for (const char* scenario : {"fast-pinch", "fast-tap"}) {
    const RunFigures f = Track(scenario, 0.0, kFirst, kLast, nullptr, 0.020, vga);
    EXPECT_GE(f.rate(), 0.98) << scenario;
    EXPECT_EQ(f.wrong_identity, 0) << scenario;
    EXPECT_LE(f.max_mm, 1.0) << scenario;
  }
}

TEST(FastScenarios, AFiveMillisecondSkewIsCarriedAcross) {
  RunFigures uncorrected;
  const RunFigures carried = Track("fast-pinch", 0.005, kFirst, kLast, &uncorrected);
  EXPECT_GE(carried.rate(), 0.98);
  EXPECT_EQ(carried.wrong_identity, 0);
  EXPECT_LE(carried.max_mm, 2.0);
  // Without carrying, the same images lose fingertips or put them millimetres off.
  EXPECT_TRUE(uncorrected.rate() < 0.98 || uncorrected.max_mm > 2.0)
      << uncorrected.rate() << " " << uncorrected.max_mm;
}

TEST(FastScenarios, TheRightCameraLeadsToo) {
  // A negative skew: the right camera exposes first, the left is the later one.
  const RunFigures f = Track("fast-tap", -0.005, kFirst, kFirst + 14);
  EXPECT_GE(f.rate(), 0.98);
  EXPECT_LE(f.max_mm, 2.0);
}

TEST(FastScenarios, SpecOptionsSetTheTiming) {
  const auto source = OpenSource("synthetic:fast-tap@640x480?skew_ms=5&exposure_ms=4", false);
  EXPECT_EQ(source->Describe(), "synthetic:fast-tap@640x480?skew_ms=5&exposure_ms=4");
  EXPECT_DOUBLE_EQ(source->fps(), 60.0);
  StereoFrame frame;
  ASSERT_EQ(source->Next(frame), FrameStatus::kFrame);
  ASSERT_EQ(source->Next(frame), FrameStatus::kFrame);
  EXPECT_EQ(frame.skew_ns, 5'000'000);
  EXPECT_EQ(frame.LeftStampNs(), 16'666'667);
  EXPECT_EQ(frame.RightStampNs(), 21'666'667);
  EXPECT_EQ(frame.stamp_ns, frame.RightStampNs());
  EXPECT_EQ(OpenSource("synthetic:fast-tap", false)->Describe(), "synthetic:fast-tap");
}

TEST(FastScenarios, BadTimingOptionsAreRefused) {
  for (const char* spec : {"synthetic:fast-tap?skew=5",
                           "synthetic:fast-tap?skew_ms=", "synthetic:fast-tap?skew_ms=abc",
                           "synthetic:fast-tap?skew_ms=40", "synthetic:fast-tap?exposure_ms=-1",
                           "synthetic:fast-tap?exposure_ms=50", "synthetic:?skew_ms=1"}) {
    EXPECT_THROW(OpenSource(spec, false), std::invalid_argument) << spec;
  }
  SyntheticTiming timing;
  timing.exposure_samples = 1;
  EXPECT_THROW(SyntheticSource("fast-tap", false, {320, 240}, {}, timing), std::invalid_argument);
}

TEST(CameraStamps, TheFrameIsAtTheLaterImage) {
  StereoFrame frame;
  frame.SetCameraStamps(1'000, 6'000);
  EXPECT_EQ(frame.stamp_ns, 6'000);
  EXPECT_EQ(frame.skew_ns, 5'000);
  EXPECT_EQ(frame.LeftStampNs(), 1'000);
  EXPECT_EQ(frame.RightStampNs(), 6'000);
  frame.SetCameraStamps(9'000, 2'000);
  EXPECT_EQ(frame.stamp_ns, 9'000);
  EXPECT_EQ(frame.LeftStampNs(), 9'000);
  EXPECT_EQ(frame.RightStampNs(), 2'000);
}

}  // namespace
}  // namespace teleop::vision
