#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "vision/fingertip.h"
#include "vision/marker_detector.h"
#include "vision/marker_tracks.h"

namespace teleop::vision {

/// Where WindowedDetector searches, with its defaults.
struct WindowOptions {
  /// Search predicted windows once every finger is tracked (false: always the full frame).
  bool enabled = true;
  /// While tracking, a full-frame pass at least every this many frames (0.5 s at 60 Hz), so
  /// what the windows cannot see (a new marker, clutter) is still looked at.
  int full_frame_every = 30;
  /// A window's half side: size_factor * the marker's size (sqrt of its area) plus its
  /// predicted motion since its last sample plus kWindowMarginPx.
  double size_factor = 2.5;
};

/// Extra half side of every search window, px (tremor, blur, prediction error).
constexpr double kWindowMarginPx = 8.0;

/// One camera's marker search over a sequence: a MarkerDetector run either over the whole
/// image or only in windows around each finger's predicted position (MarkerTracks: a
/// constant-acceleration prediction in image space). The prediction only says where to
/// look: every marker returned was measured in this image. A full-frame pass runs when a
/// finger has no track, after any finger was not found in its window, and at a low fixed
/// rate. Not thread-safe.
class WindowedDetector {
 public:
  /// Throws std::invalid_argument on bad detector options or full_frame_every < 1 or
  /// size_factor <= 0.
  WindowedDetector(std::vector<FingerMarker> fingers, MarkerDetectorOptions detector_options = {},
                   WindowOptions options = {});

  /// Markers of `image` captured at `stamp_ns` (full-image pixel coordinates). `partner`:
  /// the other camera's tracks, for the motion of a finger lost here (MarkerTracks::Motions).
  MarkerList Detect(const cv::Mat& image, int64_t stamp_ns, const MarkerTracks* partner = nullptr);
  /// A second look, in `image` (captured at `stamp_ns`, already searched by Detect into
  /// `markers`), for each finger Detect missed whose track here was still while the other
  /// camera found it in the same frame (`partner_markers` at `partner_stamp_ns`, not yet fed to
  /// `partner`): the first frame of a stroke, whose smear no motion explained. The finger is
  /// taken to start from rest at its last sample, so its speed now is twice its mean since
  /// (constant acceleration) and its smear fades ahead; it moves as the other camera saw it
  /// (MarkerTracks::Motions). What is found is added to `markers`.
  void LookAgain(const cv::Mat& image, int64_t stamp_ns, const MarkerTracks& partner,
                 int64_t partner_stamp_ns, const MarkerList& partner_markers, MarkerList& markers);
  /// LookAgain's motion for finger `f`: none unless Detect missed it here (no marker of its
  /// edge count in `markers`), its track here was still and the other camera found it near
  /// its track there; then the other camera's displacement, scaled to this camera's period,
  /// from rest (the sweep twice the displacement), fading ahead.
  std::optional<MarkerMotion> StartSeenByPartner(size_t f, int64_t stamp_ns,
                                                 const MarkerTracks& partner,
                                                 int64_t partner_stamp_ns,
                                                 const MarkerList& partner_markers,
                                                 const MarkerList& markers) const;
  /// Feeds the markers taken from this image (Detect's) to the tracks.
  void Update(int64_t stamp_ns, const MarkerList& markers);
  /// The refused candidates of the last Detect (full-image coordinates).
  const std::vector<RefusedMarker>& refused() const { return refused_; }
  /// The windows the last Detect searched (the whole image on a full-frame pass).
  const std::vector<cv::Rect>& windows() const { return windows_; }
  /// Whether the last Detect searched the whole image.
  bool full_frame() const { return full_frame_; }
  /// The image tracks.
  const MarkerTracks& tracks() const { return tracks_; }
  /// The detector itself (for a one-off full-frame search).
  MarkerDetector& detector() { return detector_; }
  /// Forgets the tracks: the next Detect is a full-frame pass.
  void Reset();

 private:
  /// The windows around the fingers' predictions (one per finger, they may overlap);
  /// empty if a finger has none.
  std::vector<cv::Rect> PredictedWindows(int64_t stamp_ns, cv::Size size) const;
  /// Whether `window` (of an image of `image` size) cuts into the white ring of `m` (found in
  /// the window, window pixels): where a full-frame search would read more of the image.
  bool CutByWindow(const MarkerDetection& m, const cv::Rect& window, cv::Size image) const;

  WindowOptions options_;
  MarkerDetector detector_;
  MarkerTracks tracks_;
  std::vector<RefusedMarker> refused_;
  std::vector<cv::Rect> windows_;
  bool full_frame_ = true;
  int frames_since_full_ = 0;
  cv::Size last_size_;
};

}  // namespace teleop::vision
