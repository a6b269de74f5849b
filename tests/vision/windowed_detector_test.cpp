#include "vision/windowed_detector.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "vision/stereo_matcher.h"
#include "vision/synthetic_source.h"

namespace teleop::vision {
namespace {

constexpr int64_t kPeriodNs = 1'000'000'000 / 30;

/// Frame `i` of synthetic:idle at 640x480 (the hand holds still, with tremor).
StereoFrame IdleFrame(int i) {
  static const SyntheticSource source("idle", false, {640, 480});
  StereoFrame frame;
  source.Render(i, frame);
  return frame;
}

/// Paints the marker of `edges` edges in `markers` over with the wall's grey.
void PaintOut(cv::Mat& image, const MarkerList& markers, int edges) {
  for (const MarkerDetection& m : markers) {
    if (m.edges == edges)
      cv::circle(image, m.centroid_px, static_cast<int>(1.3 * std::sqrt(m.area_px)),
                 cv::Scalar(145), cv::FILLED);
  }
}

TEST(WindowedDetector, OnceTrackedItSearchesSmallWindowsAndFindsTheSameMarkers) {
  WindowedDetector windowed(DefaultFingerMarkers());
  MarkerDetector full;
  for (int i = 0; i < 4; ++i) {
    const StereoFrame frame = IdleFrame(i);
    const MarkerList found = windowed.Detect(frame.left, i * kPeriodNs);
    EXPECT_EQ(windowed.full_frame(), i == 0) << "frame " << i;
    windowed.Update(i * kPeriodNs, found);
    const MarkerList reference = full.Detect(frame.left);
    ASSERT_EQ(found.size(), reference.size()) << "frame " << i;
    for (const MarkerDetection& r : reference) {
      int same = 0;
      for (const MarkerDetection& m : found)
        same += m.edges == r.edges && cv::norm(m.centroid_px - r.centroid_px) < 0.05;
      EXPECT_EQ(same, 1) << "frame " << i << " edges " << r.edges;
    }
    if (i == 0) continue;
    // Four windows, together well under a fifth of the image.
    ASSERT_EQ(windowed.windows().size(), 4u);
    int area = 0;
    for (const cv::Rect& w : windowed.windows()) area += w.area();
    EXPECT_LT(area, 640 * 480 / 5);
  }
}

TEST(WindowedDetector, ALostMarkerBringsAFullFramePassAndNoMadeUpPosition) {
  WindowedDetector windowed(DefaultFingerMarkers());
  for (int i = 0; i < 3; ++i) {
    const StereoFrame frame = IdleFrame(i);
    windowed.Update(i * kPeriodNs, windowed.Detect(frame.left, i * kPeriodNs));
  }
  StereoFrame frame = IdleFrame(3);
  MarkerDetector full;
  PaintOut(frame.left, full.Detect(frame.left), 4);
  const MarkerList found = windowed.Detect(frame.left, 3 * kPeriodNs);
  EXPECT_FALSE(windowed.full_frame());
  EXPECT_EQ(found.size(), 3u);  // the index is not there, and nothing stands in for it
  for (const MarkerDetection& m : found) EXPECT_NE(m.edges, 4);
  windowed.Update(3 * kPeriodNs, found);
  const StereoFrame next = IdleFrame(4);
  EXPECT_EQ(windowed.Detect(next.left, 4 * kPeriodNs).size(), 4u);
  EXPECT_TRUE(windowed.full_frame());  // searched everywhere after the loss
}

TEST(WindowedDetector, RunsAFullFramePassAtAFixedRate) {
  WindowOptions options;
  options.full_frame_every = 5;
  WindowedDetector windowed(DefaultFingerMarkers(), {}, options);
  const StereoFrame frame = IdleFrame(0);
  std::vector<int> full;
  for (int i = 0; i < 20; ++i) {
    windowed.Update((i + 1) * kPeriodNs, windowed.Detect(frame.left, (i + 1) * kPeriodNs));
    if (windowed.full_frame()) full.push_back(i);
  }
  EXPECT_EQ(full, std::vector<int>({0, 5, 10, 15}));
  options.enabled = false;
  WindowedDetector always(DefaultFingerMarkers(), {}, options);
  for (int i = 0; i < 3; ++i) {
    always.Update((i + 1) * kPeriodNs, always.Detect(frame.left, (i + 1) * kPeriodNs));
    EXPECT_TRUE(always.full_frame());
  }
}

TEST(WindowedDetector, StereoTrackerHoldsNoPredictionForALostFinger) {
  const StereoFrame first = IdleFrame(0);
  StereoTracker tracker(*SyntheticSource("idle", false, {640, 480}).known_calibration());
  for (int i = 0; i < 3; ++i) {
    StereoFrame frame = IdleFrame(i);
    const StereoResult r = tracker.Process(frame);
    for (const FingertipObservation& tip : r.fingertips) EXPECT_TRUE(tip.detected) << tip.finger;
  }
  StereoFrame frame = IdleFrame(3);
  MarkerDetector full;
  PaintOut(frame.left, full.Detect(frame.left), 4);
  PaintOut(frame.right, full.Detect(frame.right), 4);
  const StereoResult r = tracker.Process(frame);
  for (const FingertipObservation& tip : r.fingertips)
    EXPECT_EQ(tip.detected, tip.finger != "index") << tip.finger;
}

TEST(WindowedDetector, RefusesBadOptions) {
  WindowOptions options;
  options.full_frame_every = 0;
  EXPECT_THROW(WindowedDetector(DefaultFingerMarkers(), {}, options), std::invalid_argument);
  options = {};
  options.size_factor = 0.0;
  EXPECT_THROW(WindowedDetector(DefaultFingerMarkers(), {}, options), std::invalid_argument);
  StereoTracker tracker;
  EXPECT_THROW(tracker.SetWindowOptions(options), std::invalid_argument);
}

}  // namespace
}  // namespace teleop::vision
