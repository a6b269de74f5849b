#include "vision/windowed_detector.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "vision/marker_coarse.h"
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

// On `pinch` at 640x480 the ring's marker lies in the middle finger's window too, near its
// edge: taken from there, its white ring was cut and its centre moved by up to 0.08 px (0.36 mm
// in 3D). A marker is taken only from a window that holds its whole ring, so windows and full
// frames agree (measured 0.0086 px, 0.030 mm; before: 0.079 px, 0.362 mm).
TEST(WindowedDetector, WindowsAndFullFramesGiveTheSameFingertipsOnAPinch) {
  const SyntheticSource source("pinch", false, {640, 480});
  StereoTracker windowed(*source.known_calibration()), full(*source.known_calibration());
  WindowOptions off;
  off.enabled = false;
  full.SetWindowOptions(off);
  constexpr int kFrames = 120;
  int full_passes = 0, compared = 0;
  double max_mm = 0.0;
  for (int i = 0; i < kFrames; ++i) {
    StereoFrame frame;
    source.Render(i * source.frames() / kFrames, frame);
    frame.stamp_ns = i * kPeriodNs;
    const StereoResult a = windowed.Process(frame), b = full.Process(frame);
    full_passes += windowed.left_search().full_frame() ? 1 : 0;
    ASSERT_EQ(a.fingertips.size(), b.fingertips.size());
    for (size_t k = 0; k < a.fingertips.size(); ++k) {
      const FingertipObservation &p = a.fingertips[k], &q = b.fingertips[k];
      EXPECT_EQ(p.detected, q.detected) << "frame " << i << " " << p.finger;
      if (!p.detected || !q.detected) continue;
      double d2 = 0.0;
      for (int j = 0; j < 3; ++j)
        d2 += (p.position_m[j] - q.position_m[j]) * (p.position_m[j] - q.position_m[j]);
      max_mm = std::max(max_mm, 1e3 * std::sqrt(d2));
      ++compared;
    }
  }
  EXPECT_GT(compared, 3 * kFrames);
  EXPECT_LT(full_passes, kFrames / 5);  // the windows were searched
  EXPECT_LT(max_mm, 0.06);
}

// A window's local levels: SpreadExtremes gives what cv::dilate / cv::erode give.
TEST(WindowedDetector, SpreadExtremesIsDilateAndErode) {
  cv::RNG rng(7);
  for (const cv::Size size : {cv::Size(1, 1), cv::Size(5, 3), cv::Size(12, 12), cv::Size(13, 9),
                              cv::Size(30, 7), cv::Size(14, 14)}) {
    for (const int radius : {0, 1, 6}) {
      cv::Mat hi(size, CV_8UC1), lo(size, CV_8UC1), dilated, eroded;
      rng.fill(hi, cv::RNG::UNIFORM, 0, 256);
      rng.fill(lo, cv::RNG::UNIFORM, 0, 256);
      const cv::Mat square =
          cv::getStructuringElement(cv::MORPH_RECT, {2 * radius + 1, 2 * radius + 1});
      cv::dilate(hi, dilated, square);
      cv::erode(lo, eroded, square);
      std::vector<uint8_t> work;
      SpreadExtremes(hi, lo, radius, work);
      EXPECT_EQ(cv::countNonZero(hi != dilated), 0) << size << " radius " << radius;
      EXPECT_EQ(cv::countNonZero(lo != eroded), 0) << size << " radius " << radius;
    }
  }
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
