#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>

#include "vision/encoded_image.h"
#include "vision/stereo_calibration.h"

namespace teleop::vision {

/// One stereo frame: two images and their capture stamps. The cameras may not expose
/// together (two USB webcams): `skew_ns` says how far apart they did.
struct StereoFrame {
  int64_t index = 0;     ///< frame number from the start of the source
  int64_t stamp_ns = 0;  ///< the frame's capture time, ns: the later image's (mid-exposure)
  int64_t skew_ns = 0;   ///< right image's capture time minus the left's, ns (0: together)
  cv::Mat left, right;   ///< 8-bit images (grey or BGR), same size
  /// Each image as its camera delivered it (an MJPEG webcam's JPEG), when the source has it:
  /// DecodeImage of these bytes gives `left` / `right` exactly; empty otherwise.
  EncodedImage left_encoded, right_encoded;
  /// The left image's capture time, ns.
  int64_t LeftStampNs() const { return skew_ns > 0 ? stamp_ns - skew_ns : stamp_ns; }
  /// The right image's capture time, ns.
  int64_t RightStampNs() const { return skew_ns < 0 ? stamp_ns + skew_ns : stamp_ns; }
  /// Sets the stamps from each image's capture time, ns (stamp_ns: the later one).
  void SetCameraStamps(int64_t left_ns, int64_t right_ns) {
    stamp_ns = left_ns > right_ns ? left_ns : right_ns;
    skew_ns = right_ns - left_ns;
  }
  /// True fingertip positions in the camera frame (m), when the source knows them
  /// (synthetic). Keyed by finger name.
  std::optional<std::map<std::string, std::array<double, 3>>> truth;
};

/// Result of asking a source for its next frame.
enum class FrameStatus { kFrame, kEnd, kNotReady, kFailed };

/// A producer of stereo frames. Construction fails with std::runtime_error if the
/// source cannot be opened (missing file, missing device).
class FrameSource {
 public:
  virtual ~FrameSource() = default;
  /// Next frame into `frame`. kEnd: the source is exhausted; kNotReady: nothing yet
  /// (live); kFailed: the device failed (message in last_error()), may recover.
  virtual FrameStatus Next(StereoFrame& frame) = 0;
  /// Human-readable description, e.g. "synthetic:pinch".
  virtual std::string Describe() const = 0;
  /// The last failure, empty if none.
  virtual std::string last_error() const { return {}; }
  /// Nominal frame rate, Hz (0 if unknown).
  virtual double fps() const { return 0.0; }
  /// Frames the source gives before kEnd, when it knows (-1: unknown or endless).
  virtual int64_t frame_count() const { return -1; }
  /// The exact calibration of the rig, if the source knows it (synthetic).
  virtual std::optional<StereoCalibration> known_calibration() const { return std::nullopt; }
};

/// Opens a source from its DESIGN.md §5 spec: synthetic[:SCENARIO[@WxH][?skew_ms=S&
/// exposure_ms=E]] (SyntheticTiming: the right camera S ms after the left, E ms exposures),
/// images:DIR, video:LEFT,RIGHT, cameras:L,R, sbs:DEV. `loop` makes finite sources repeat (serve).
/// Throws std::invalid_argument / std::runtime_error with a clear message.
std::unique_ptr<FrameSource> OpenSource(const std::string& spec, bool loop);

}  // namespace teleop::vision
