#include "vision/marker_tracks.h"

#include <gtest/gtest.h>

namespace teleop::vision {
namespace {

constexpr int64_t kMs = 1'000'000;

/// A point moving with constant acceleration: p(t) = p0 + v t + a t^2 / 2 (t in s).
cv::Point2d Accelerating(double t) {
  return {100.0 + 400.0 * t + 0.5 * 3000.0 * t * t, 50.0 - 200.0 * t + 0.5 * 1000.0 * t * t};
}

TEST(ImageTrack, CarriesAConstantAccelerationExactly) {
  ImageTrack track;
  for (int k = 0; k < 3; ++k) track.Add(k * 16 * kMs, Accelerating(k * 0.016));
  // A new measurement at 48 ms carried 5 ms on: the parabola through it and the last two.
  const cv::Point2d carried = track.Extrapolate(48 * kMs, Accelerating(0.048), 53 * kMs);
  EXPECT_NEAR(carried.x, Accelerating(0.053).x, 1e-6);
  EXPECT_NEAR(carried.y, Accelerating(0.053).y, 1e-6);
  const std::optional<cv::Point2d> predicted = track.Predict(48 * kMs);
  ASSERT_TRUE(predicted);
  EXPECT_NEAR(predicted->x, Accelerating(0.048).x, 1e-6);
}

TEST(ImageTrack, WithOneEarlierSampleItIsAConstantVelocity) {
  ImageTrack track;
  track.Add(0, {10.0, 20.0});
  const cv::Point2d carried = track.Extrapolate(10 * kMs, {20.0, 20.0}, 15 * kMs);
  EXPECT_NEAR(carried.x, 25.0, 1e-9);
  EXPECT_NEAR(carried.y, 20.0, 1e-9);
}

TEST(ImageTrack, WithoutRecentSamplesAMeasurementStaysPut) {
  ImageTrack track;
  EXPECT_FALSE(track.Predict(0));
  const cv::Point2d alone = track.Extrapolate(0, {3.0, 4.0}, 5 * kMs);
  EXPECT_EQ(alone, cv::Point2d(3.0, 4.0));
  track.Add(0, {0.0, 0.0});
  // 200 ms later the old sample is too old to say how the marker moves.
  const int64_t later = ImageTrack::kMaxAgeNs + 100 * kMs;
  EXPECT_EQ(track.Extrapolate(later, {3.0, 4.0}, later + 5 * kMs), cv::Point2d(3.0, 4.0));
  EXPECT_FALSE(track.Predict(later));
}

TEST(ImageTrack, StampsThatGoBackStartItAgain) {
  ImageTrack track;
  track.Add(100 * kMs, {0.0, 0.0});
  track.Add(116 * kMs, {10.0, 0.0});
  EXPECT_FALSE(track.Predict(50 * kMs));  // another clock: no prediction
  track.Add(50 * kMs, {99.0, 0.0});
  EXPECT_EQ(track.size(), 1);
  EXPECT_EQ(*track.Predict(60 * kMs), cv::Point2d(99.0, 0.0));
}

TEST(MarkerTracks, EachFingerFollowsItsOwnMarkerNearestItsPrediction) {
  MarkerTracks tracks;  // thumb 3, index 4, middle 5, ring 6
  const auto marker = [](int edges, double x, double y) {
    MarkerDetection m;
    m.edges = edges;
    m.centroid_px = {x, y};
    return m;
  };
  tracks.Update(0, {marker(4, 100, 100), marker(3, 300, 100)});
  tracks.Update(16 * kMs, {marker(4, 110, 100), marker(3, 300, 100)});
  // Two squares now: the one near the index's prediction (120, 100) is its marker.
  tracks.Update(32 * kMs, {marker(4, 400, 400), marker(4, 121, 100)});
  const ImageTrack* index = tracks.TrackOfEdges(4);
  ASSERT_NE(index, nullptr);
  EXPECT_EQ(index->size(), 3);
  EXPECT_NEAR(index->Predict(32 * kMs)->x, 121.0, 1e-9);
  // The thumb was not seen at 32 ms: it keeps its samples, no measurement is made up.
  EXPECT_EQ(tracks.TrackOfEdges(3)->size(), 2);
  EXPECT_EQ(tracks.TrackOfEdges(3)->last_stamp_ns(), 16 * kMs);
  // Two squares and no track: neither is taken.
  MarkerTracks fresh;
  fresh.Update(0, {marker(4, 400, 400), marker(4, 121, 100)});
  EXPECT_EQ(fresh.TrackOfEdges(4)->size(), 0);
  EXPECT_EQ(fresh.TrackOfEdges(7), nullptr);
}

TEST(ImageTrack, VelocityIsTheSlopeOfThePrediction) {
  ImageTrack track;
  EXPECT_FALSE(track.Velocity(0));
  track.Add(0, Accelerating(0.0));
  EXPECT_FALSE(track.Velocity(16 * kMs));  // one sample: no motion known
  for (int k = 1; k < 3; ++k) track.Add(k * 16 * kMs, Accelerating(k * 0.016));
  // v(t) = (400 + 3000 t, -200 + 1000 t) px/s, exactly for the parabola.
  const std::optional<cv::Point2d> v = track.Velocity(48 * kMs);
  ASSERT_TRUE(v);
  EXPECT_NEAR(v->x, 400.0 + 3000.0 * 0.048, 1e-6);
  EXPECT_NEAR(v->y, -200.0 + 1000.0 * 0.048, 1e-6);
  EXPECT_FALSE(track.Velocity(16 * kMs));  // before the newest sample
}

/// A detected marker of `edges` edges at `p`, 20 px across.
MarkerDetection At(int edges, cv::Point2d p) {
  MarkerDetection m;
  m.edges = edges;
  m.centroid_px = p;
  m.area_px = 400.0;
  return m;
}

TEST(MarkerTracks, MotionsAreEachTrackedFingersPredictionAndSweep) {
  MarkerTracks tracks;  // thumb 3, index 4, middle 5, ring 6
  // The index moves 6 px a frame along x; the thumb stands still; the others are not seen.
  for (int k = 0; k < 3; ++k)
    tracks.Update(k * 16 * kMs, {At(4, {100.0 + 6.0 * k, 50.0}), At(3, {20.0, 30.0})});
  const std::vector<MarkerMotion> motions = tracks.Motions(48 * kMs);
  ASSERT_EQ(motions.size(), 2u);
  for (const MarkerMotion& m : motions) {
    const bool index = m.edges == 4;
    EXPECT_NEAR(m.at_px.x, index ? 118.0 : 20.0, 1e-6);
    EXPECT_NEAR(m.sweep_px.x, index ? 6.0 : 0.0, 1e-6);  // 375 px/s over the 16 ms since
    EXPECT_NEAR(m.sweep_px.y, 0.0, 1e-6);
  }
  EXPECT_TRUE(tracks.Motions(32 * kMs).empty());  // not after the last samples
}

// Where each motion's smear fades: ahead for a finger speeding up, behind for one slowing
// down, neither at a steady speed; behind for fingers closing on one another (a pinch closing:
// they stop at the contact), not for ones moving apart or far from each other.
TEST(MarkerTracks, MotionsSayWhereTheSmearFades) {
  const auto faint_ends = [](const std::vector<double>& index_x,
                             const std::vector<double>& thumb_x) {
    MarkerTracks tracks;  // thumb 3, index 4
    for (size_t k = 0; k < index_x.size(); ++k)
      tracks.Update(static_cast<int64_t>(k) * 16 * kMs,
                    {At(4, {index_x[k], 50.0}), At(3, {thumb_x[k], 50.0})});
    std::pair<int, int> out{9, 9};  // index, thumb
    for (const MarkerMotion& m : tracks.Motions(48 * kMs))
      (m.edges == 4 ? out.first : out.second) = m.faint_end;
    return out;
  };
  // Far apart (the thumb 300 px on): speeding up, slowing down, steady.
  EXPECT_EQ(faint_ends({100, 102, 110}, {400, 400, 400}).first, 1);
  EXPECT_EQ(faint_ends({100, 112, 120}, {400, 400, 400}).first, -1);
  EXPECT_EQ(faint_ends({100, 106, 112}, {400, 400, 400}).first, 0);
  // Closing at a steady speed within reach (markers 20 px, 40 px apart after the next frame).
  EXPECT_EQ(faint_ends({100, 106, 112}, {170, 164, 158}), std::make_pair(-1, -1));
  // Moving apart, or the thumb following the index at its speed: neither.
  EXPECT_EQ(faint_ends({112, 106, 100}, {158, 164, 170}), std::make_pair(0, 0));
  EXPECT_EQ(faint_ends({100, 106, 112}, {140, 146, 152}), std::make_pair(0, 0));
}

TEST(MarkerTracks, AFingerLostHereMovesAsTheOtherCameraSawIt) {
  // Both cameras see the index still at frames 0-1; at frame 2 it moves 5 px along x in the
  // right image and this (left) camera loses it.
  MarkerTracks left, right;
  for (int k = 0; k < 2; ++k) {
    left.Update(k * 16 * kMs, {At(4, {200.0, 50.0})});
    right.Update(k * 16 * kMs, {At(4, {150.0, 50.0})});
  }
  left.Update(32 * kMs, {});
  right.Update(32 * kMs, {At(4, {155.0, 50.0})});
  const std::vector<MarkerMotion> alone = left.Motions(48 * kMs);
  ASSERT_EQ(alone.size(), 1u);
  EXPECT_NEAR(cv::norm(alone[0].sweep_px), 0.0, 1e-9);  // its own track says still
  const std::vector<MarkerMotion> carried = left.Motions(48 * kMs, &right);
  ASSERT_EQ(carried.size(), 1u);
  // The right's parabola through 150, 150, 155 (p = 150 + 5/512 t (t - 16), t in ms): at 48 ms
  // 165, 15 px on from frame 1 (the left's last sample); slope 781.25 px/s there, 12.5 px over
  // the 16 ms period.
  EXPECT_NEAR(carried[0].at_px.x, 215.0, 1e-6);
  EXPECT_NEAR(carried[0].at_px.y, 50.0, 1e-6);
  EXPECT_NEAR(carried[0].sweep_px.x, 12.5, 1e-6);
  // A finger both cameras see keeps its own motion.
  left.Update(48 * kMs, {At(4, {215.0, 50.0})});
  right.Update(48 * kMs, {At(4, {165.0, 50.0})});
  EXPECT_NEAR(left.Motions(64 * kMs, &right)[0].at_px.x, left.Motions(64 * kMs)[0].at_px.x, 1e-9);
}

}  // namespace
}  // namespace teleop::vision
