#pragma once

#include <array>
#include <chrono>
#include <memory>
#include <opencv2/videoio.hpp>
#include <string>
#include <vector>

#include "vision/stereo_frame.h"

namespace teleop::vision {

/// The `video:LEFT,RIGHT` source: two video files read with cv::VideoCapture, frame by
/// frame together; it ends when either ends. Stamps: frame i at i / (the file's fps,
/// 30 if unknown). Motion JPEG files are read raw: each frame's JPEG bytes come with it
/// (StereoFrame::left_encoded), decoded by DecodeImage (8-bit grey or BGR, as `images:`
/// decodes a recording of them); other codecs (H.264, ...) as FFmpeg decodes them (8-bit
/// BGR). A frame that does not decode gives kFailed (last_error() names it) and is skipped.
class VideoPairSource : public FrameSource {
 public:
  /// Throws std::runtime_error if a file is missing or cannot be decoded, or if the
  /// two videos' frame sizes differ.
  VideoPairSource(const std::string& left_path, const std::string& right_path, bool loop);

  FrameStatus Next(StereoFrame& frame) override;
  std::string Describe() const override { return "video:" + left_path_ + "," + right_path_; }
  std::string last_error() const override { return last_error_; }
  double fps() const override { return fps_; }

 private:
  void Open();

  std::string left_path_, right_path_;
  bool loop_;
  cv::VideoCapture left_, right_;
  std::array<bool, 2> raw_{};  ///< left, right: Motion JPEG read as undecoded packets
  std::string last_error_;
  double fps_ = 30.0;
  int64_t index_ = 0;
};

/// The pixel format asked of a live device (spec option `?format=`).
enum class CaptureFormat {
  kMjpeg,   ///< Motion JPEG (the default): full rate at 720p and more, bytes kept as delivered
  kYuyv,    ///< uncompressed YUYV 4:2:2: no JPEG artefacts, lower rates at large sizes
  kDevice,  ///< whatever the device is set to
};

/// Capture options of live devices (spec suffix `@WxH`, `@FPS` and `?format=`); 0 keeps
/// the device's default.
struct CaptureOptions {
  int width = 0, height = 0;
  double fps = 0.0;
  CaptureFormat format = CaptureFormat::kMjpeg;
};

/// The `cameras:L,R` (two devices) and `sbs:DEV` (one side-by-side device, split into
/// its left and right halves) sources. A device is an index (`0`) or a path
/// (`/dev/video0`), opened through V4L2 and asked for MJPEG (or the options' format): two
/// cameras that deliver MJPEG
/// give their undecoded JPEG buffers (StereoFrame::left_encoded, decoded once by
/// DecodeImage, so a recording keeps the bytes and replays to the same pixels); a device
/// without MJPEG, and sbs:, as OpenCV decodes them. A damaged JPEG frame gives kFailed
/// (last_error() says so) and is skipped, the device staying open. Both devices are grabbed first
/// and then retrieved; each image is stamped with its driver's capture stamp (steady clock), or its
/// grab's midpoint when the driver gives none, so the frame's skew_ns is the cameras' own (sbs: 0).
/// A device that stops delivering: Next returns kFailed with last_error() set, and later calls try
/// to reopen it at most once a second (kFailed until it is back).
class CameraSource : public FrameSource {
 public:
  /// `devices`: two for cameras:, one for sbs: (`side_by_side`). Throws
  /// std::runtime_error("cannot open camera /dev/video0 ...") if a device is missing.
  CameraSource(const std::vector<std::string>& devices, bool side_by_side,
               const CaptureOptions& options);

  FrameStatus Next(StereoFrame& frame) override;
  std::string Describe() const override;
  std::string last_error() const override { return last_error_; }
  double fps() const override { return fps_; }

 private:
  /// Opens every device; returns an error message, empty on success.
  std::string OpenAll();
  FrameStatus Fail(const std::string& message);

  std::vector<std::string> devices_;
  bool side_by_side_;
  CaptureOptions options_;
  std::vector<std::unique_ptr<cv::VideoCapture>> captures_;
  std::vector<bool> raw_;  ///< per device: MJPEG delivered undecoded (CAP_PROP_CONVERT_RGB off)
  bool failed_ = false;
  std::chrono::steady_clock::time_point last_attempt_{};
  std::string last_error_;
  double fps_ = 0.0;
  int64_t index_ = 0;
};

}  // namespace teleop::vision
