#include "vision/video_source.h"

#include <array>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "common/steady_clock.h"
#include "vision/encoded_image.h"

namespace teleop::vision {

namespace {

std::string SizeText(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

bool IsIndex(const std::string& device) {
  return !device.empty() && device.size() < 4 &&
         device.find_first_not_of("0123456789") == std::string::npos;
}

/// A grabbed frame's capture time, ns (steady clock): the driver's buffer stamp (V4L2
/// reports it on CLOCK_MONOTONIC as CAP_PROP_POS_MSEC) when it is plausible, at most
/// 200 ms before the grab began and not after it ended; else the grab's midpoint.
int64_t DriverStampNs(cv::VideoCapture& capture, int64_t before_ns, int64_t after_ns) {
  const double driver_ms = capture.get(cv::CAP_PROP_POS_MSEC);
  const int64_t driver_ns = static_cast<int64_t>(std::llround(driver_ms * 1e6));
  if (std::isfinite(driver_ms) && driver_ns >= before_ns - 200'000'000 && driver_ns <= after_ns)
    return driver_ns;
  return before_ns + (after_ns - before_ns) / 2;
}

/// True if `capture` delivers Motion JPEG (fourcc MJPG or JPEG): every frame a whole JPEG.
bool IsMotionJpeg(const cv::VideoCapture& capture) {
  const int fourcc = static_cast<int>(capture.get(cv::CAP_PROP_FOURCC));
  std::string code(4, ' ');
  for (int i = 0; i < 4; ++i) code[i] = static_cast<char>(std::tolower((fourcc >> (8 * i)) & 0xFF));
  return code == "mjpg" || code == "jpeg";
}

/// Decodes a raw (still encoded) frame into `image`, keeping its bytes in `encoded`; false
/// if the bytes are not a readable JPEG.
bool DecodeDelivered(const cv::Mat& delivered, cv::Mat& image, EncodedImage& encoded) {
  image = IsJpeg(delivered) ? DecodeImage(delivered) : cv::Mat();
  encoded = image.empty() ? EncodedImage{} : EncodedImage{delivered, "jpg"};
  return !image.empty();
}

}  // namespace

VideoPairSource::VideoPairSource(const std::string& left_path, const std::string& right_path,
                                 bool loop)
    : left_path_(left_path), right_path_(right_path), loop_(loop) {
  for (const std::string& path : {left_path_, right_path_}) {
    if (!std::filesystem::is_regular_file(path))
      throw std::runtime_error("cannot open video " + path + ": no such file");
  }
  Open();
  const int lw = static_cast<int>(left_.get(cv::CAP_PROP_FRAME_WIDTH));
  const int lh = static_cast<int>(left_.get(cv::CAP_PROP_FRAME_HEIGHT));
  const int rw = static_cast<int>(right_.get(cv::CAP_PROP_FRAME_WIDTH));
  const int rh = static_cast<int>(right_.get(cv::CAP_PROP_FRAME_HEIGHT));
  if (lw != rw || lh != rh) {
    throw std::runtime_error("video sizes differ: " + left_path_ + " is " + SizeText(lw, lh) +
                             " but " + right_path_ + " is " + SizeText(rw, rh));
  }
  const double fps = left_.get(cv::CAP_PROP_FPS);
  if (fps > 0 && fps < 1000) fps_ = fps;
}

void VideoPairSource::Open() {
  for (int side = 0; side < 2; ++side) {
    const std::string& path = side == 0 ? left_path_ : right_path_;
    cv::VideoCapture& capture = side == 0 ? left_ : right_;
    capture.open(path, cv::CAP_FFMPEG);
    if (!capture.isOpened())
      throw std::runtime_error("cannot open video " + path + " (unreadable or unknown format)");
    // Motion JPEG read raw (FFmpeg's packets, before decoding): the frames' own JPEG bytes.
    raw_[side] = IsMotionJpeg(capture) && capture.set(cv::CAP_PROP_FORMAT, -1);
  }
}

FrameStatus VideoPairSource::Next(StereoFrame& frame) {
  bool ok = left_.grab() && right_.grab();
  if (!ok && loop_ && index_ > 0) {
    Open();
    ok = left_.grab() && right_.grab();
  }
  std::array<cv::Mat, 2> delivered;  // fresh buffers: a frame's encoded bytes stay its own
  if (!ok || !left_.retrieve(delivered[0]) || !right_.retrieve(delivered[1]) ||
      delivered[0].empty() || delivered[1].empty()) {
    return FrameStatus::kEnd;
  }
  const int64_t index = index_++;
  for (int side = 0; side < 2; ++side) {
    cv::Mat& image = side == 0 ? frame.left : frame.right;
    EncodedImage& encoded = side == 0 ? frame.left_encoded : frame.right_encoded;
    if (!raw_[side]) {
      image = delivered[side];
      encoded = {};
    } else if (!DecodeDelivered(delivered[side], image, encoded)) {
      last_error_ = "video " + (side == 0 ? left_path_ : right_path_) + " frame " +
                    std::to_string(index) + " is not a readable JPEG";
      return FrameStatus::kFailed;
    }
  }
  if (frame.left.size() != frame.right.size()) {
    last_error_ = "video frame " + std::to_string(index) + ": left and right sizes differ";
    return FrameStatus::kFailed;
  }
  frame.index = index;
  frame.stamp_ns = static_cast<int64_t>(index * 1e9 / fps_);
  frame.skew_ns = 0;
  frame.truth.reset();
  last_error_.clear();
  return FrameStatus::kFrame;
}

CameraSource::CameraSource(const std::vector<std::string>& devices, bool side_by_side,
                           const CaptureOptions& options)
    : devices_(devices), side_by_side_(side_by_side), options_(options) {
  if (devices_.size() != (side_by_side_ ? 1u : 2u)) {
    throw std::invalid_argument(side_by_side_ ? "sbs: needs one device"
                                              : "cameras: needs two devices");
  }
  const std::string error = OpenAll();
  if (!error.empty()) throw std::runtime_error(error);
}

std::string CameraSource::OpenAll() {
  captures_.clear();
  raw_.clear();
  for (const std::string& device : devices_) {
    if (!IsIndex(device) && !std::filesystem::exists(device)) {
      return "cannot open camera " + device + ": no such device";
    }
    auto capture = std::make_unique<cv::VideoCapture>();
    const bool opened = IsIndex(device) ? capture->open(std::stoi(device), cv::CAP_V4L2)
                                        : capture->open(device, cv::CAP_V4L2);
    if (!opened || !capture->isOpened()) return "cannot open camera " + device;
    // The format first (before the size: the driver picks sizes per format). MJPEG by
    // default: at 720p and more webcams give full rate only in MJPEG, and the recorder
    // keeps its bytes.
    if (options_.format == CaptureFormat::kMjpeg)
      capture->set(cv::CAP_PROP_FOURCC, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'));
    if (options_.format == CaptureFormat::kYuyv)
      capture->set(cv::CAP_PROP_FOURCC, cv::VideoWriter::fourcc('Y', 'U', 'Y', 'V'));
    if (options_.width > 0) capture->set(cv::CAP_PROP_FRAME_WIDTH, options_.width);
    if (options_.height > 0) capture->set(cv::CAP_PROP_FRAME_HEIGHT, options_.height);
    if (options_.fps > 0) capture->set(cv::CAP_PROP_FPS, options_.fps);
    fps_ = capture->get(cv::CAP_PROP_FPS);
    // Two cameras in MJPEG: the driver's undecoded buffers (decoded once in Next). One
    // side-by-side device cannot keep per-camera bytes: OpenCV decodes it.
    raw_.push_back(!side_by_side_ && IsMotionJpeg(*capture) &&
                   capture->set(cv::CAP_PROP_CONVERT_RGB, 0));
    captures_.push_back(std::move(capture));
  }
  return {};
}

FrameStatus CameraSource::Fail(const std::string& message) {
  failed_ = true;
  last_error_ = message;
  last_attempt_ = std::chrono::steady_clock::now();
  captures_.clear();
  return FrameStatus::kFailed;
}

FrameStatus CameraSource::Next(StereoFrame& frame) {
  if (failed_) {
    if (std::chrono::steady_clock::now() - last_attempt_ < std::chrono::seconds(1))
      return FrameStatus::kFailed;
    const std::string error = OpenAll();
    if (!error.empty()) return Fail(error + " (reopen failed)");
    failed_ = false;
  }
  std::array<int64_t, 2> stamps_ns{};
  for (size_t i = 0; i < captures_.size(); ++i) {
    const int64_t before_ns = common::SteadyNowNs();
    if (!captures_[i]->grab()) return Fail("camera " + devices_[i] + " stopped delivering frames");
    stamps_ns[i] = DriverStampNs(*captures_[i], before_ns, common::SteadyNowNs());
  }
  if (captures_.size() == 1) stamps_ns[1] = stamps_ns[0];
  std::vector<cv::Mat> images(captures_.size());
  std::array<EncodedImage, 2> encoded;
  for (size_t i = 0; i < captures_.size(); ++i) {
    if (!captures_[i]->retrieve(images[i]) || images[i].empty()) {
      return Fail("camera " + devices_[i] + " returned an empty frame");
    }
    const cv::Mat delivered = images[i];  // keeps the bytes while images[i] takes the pixels
    if (raw_[i] && !DecodeDelivered(delivered, images[i], encoded[i])) {
      // One damaged frame (USB trouble): skip it, the device stays open.
      last_error_ = "camera " + devices_[i] + " delivered a damaged JPEG frame";
      return FrameStatus::kFailed;
    }
  }
  if (side_by_side_) {
    const int half = images[0].cols / 2;
    frame.left = images[0](cv::Rect(0, 0, half, images[0].rows)).clone();
    frame.right = images[0](cv::Rect(half, 0, half, images[0].rows)).clone();
  } else {
    if (images[0].size() != images[1].size()) {
      return Fail("cameras deliver different sizes: " + SizeText(images[0].cols, images[0].rows) +
                  " and " + SizeText(images[1].cols, images[1].rows));
    }
    frame.left = images[0];
    frame.right = images[1];
  }
  frame.left_encoded = encoded[0];
  frame.right_encoded = encoded[1];
  frame.index = index_++;
  frame.SetCameraStamps(stamps_ns[0], stamps_ns[1]);
  frame.truth.reset();
  last_error_.clear();
  return FrameStatus::kFrame;
}

std::string CameraSource::Describe() const {
  std::string text =
      side_by_side_ ? "sbs:" + devices_[0] : "cameras:" + devices_[0] + "," + devices_[1];
  if (options_.width > 0) text += "@" + SizeText(options_.width, options_.height);
  if (options_.fps > 0) text += "@" + std::to_string(static_cast<int>(options_.fps));
  if (options_.format == CaptureFormat::kYuyv) text += "?format=yuyv";
  if (options_.format == CaptureFormat::kDevice) text += "?format=device";
  return text;
}

}  // namespace teleop::vision
