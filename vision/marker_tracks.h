#pragma once

#include <array>
#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "vision/fingertip.h"
#include "vision/marker_smear.h"

namespace teleop::vision {

/// The recent measured image positions of one marker in one camera (distorted pixels, at
/// their capture stamps) and what they predict: a polynomial through the last three (a
/// constant acceleration; two: a constant velocity). Predictions only seed search windows
/// and carry a measurement across a camera skew; they are never a measurement themselves.
class ImageTrack {
 public:
  /// Samples older than this before the newest are forgotten (a lost marker's track ends).
  static constexpr int64_t kMaxAgeNs = 100'000'000;

  /// Adds a measurement at `stamp_ns`; one not after the newest sample starts the track again.
  void Add(int64_t stamp_ns, const cv::Point2d& px);
  /// Forgets every sample.
  void Clear() { count_ = 0; }
  /// Samples kept (0..3).
  int size() const { return count_; }
  /// Stamp of the newest sample, ns (only when size() > 0).
  int64_t last_stamp_ns() const { return stamps_ns_[0]; }

  /// The position at `stamp_ns` predicted from the samples no older than kMaxAgeNs before it
  /// (nullopt without any, or when `stamp_ns` is before the newest sample).
  std::optional<cv::Point2d> Predict(int64_t stamp_ns) const;
  /// The image velocity at `stamp_ns`, px/s: the slope of Predict's polynomial (nullopt
  /// when Predict has fewer than two samples to go on).
  std::optional<cv::Point2d> Velocity(int64_t stamp_ns) const;
  /// The sample nearest `stamp_ns`, if one is within `within_ns` of it.
  std::optional<cv::Point2d> SampleNear(int64_t stamp_ns, int64_t within_ns) const;
  /// Carries a new measurement `px` at `stamp_ns` to `target_ns` along the track: the
  /// polynomial through it and the samples before it (no older than kMaxAgeNs), evaluated
  /// at `target_ns`; `px` itself without earlier samples.
  cv::Point2d Extrapolate(int64_t stamp_ns, const cv::Point2d& px, int64_t target_ns) const;

 private:
  /// The samples no older than kMaxAgeNs before `stamp_ns` (none when it is before the newest),
  /// newest first, into t (s since the newest) and p; returns how many.
  int RecentSamples(int64_t stamp_ns, double* t, cv::Point2d* p) const;

  std::array<int64_t, 3> stamps_ns_{};  ///< newest first
  std::array<cv::Point2d, 3> px_{};
  int count_ = 0;
};

/// One camera's ImageTrack per finger of a finger table, fed with each frame's markers.
class MarkerTracks {
 public:
  /// A marker further than this from its prediction is not taken for the finger, px.
  static constexpr double kGatePx = 80.0;

  /// Tracks for `fingers` (their edge counts pick their markers).
  explicit MarkerTracks(std::vector<FingerMarker> fingers = DefaultFingerMarkers());

  /// Adds each finger's marker in `markers` (captured at `stamp_ns`): the one of its edge
  /// count nearest its prediction (within kGatePx), or the only one when it has none. A
  /// finger without one keeps its samples (they age out).
  void Update(int64_t stamp_ns, const MarkerList& markers);
  /// The finger of table position `finger`.
  const ImageTrack& track(size_t finger) const { return tracks_[finger]; }
  /// sqrt(area) of the finger's last marker taken, px (0 before one).
  double size_px(size_t finger) const { return sizes_px_[finger]; }
  /// Whether the last Update took a marker for every finger.
  bool all_found() const { return all_found_; }
  /// Each tracked finger's motion at `stamp_ns` (a later stamp than its last sample): its
  /// predicted position and its velocity times the time since that sample (a frame period on
  /// consecutive frames). They only let a smear along the motion through the occlusion tests.
  /// `partner`: the other camera's tracks of the same finger table. A finger this camera has
  /// lost since the partner last saw it (no sample here for the partner's latest frames) moves
  /// as the partner saw it: this camera's last sample carried by the partner's displacement
  /// since then, the partner's velocity for the sweep (a near-parallel rig's cameras see alike
  /// image motions; depth motion differs by the disparity's change). Each motion's faint end
  /// (MarkerMotion::faint_end): the track's speed now against at its last sample, and -1 for
  /// fingers closing on one another (they stop at the contact).
  std::vector<MarkerMotion> Motions(int64_t stamp_ns, const MarkerTracks* partner = nullptr) const;
  /// The track of the finger whose marker has `edges` edges (nullptr: none).
  const ImageTrack* TrackOfEdges(int edges) const;
  /// Forgets everything.
  void Clear();
  /// The finger table.
  const std::vector<FingerMarker>& fingers() const { return fingers_; }

 private:
  std::vector<FingerMarker> fingers_;
  std::vector<ImageTrack> tracks_;
  std::vector<double> sizes_px_;
  bool all_found_ = false;
};

}  // namespace teleop::vision
