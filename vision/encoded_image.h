#pragma once

#include <opencv2/core.hpp>
#include <string>

namespace teleop::vision {

/// One camera's image as its camera or file delivered it, still encoded (an MJPEG webcam's
/// JPEG bytes), so a recording keeps these bytes instead of re-encoding the pixels.
struct EncodedImage {
  cv::Mat bytes;       ///< the encoded image, 1xN CV_8UC1 (shared on copy); empty: none
  std::string format;  ///< the encoding as a file extension, e.g. "jpg"
  /// True if there are no bytes.
  bool empty() const { return bytes.empty(); }
};

/// Decodes `bytes` the one way the live sources and the `images:` replay both do
/// (cv::imdecode unchanged, alpha dropped), so the same bytes give the same pixels: an 8-bit
/// grey or BGR image, or an empty Mat if the bytes are not an 8-bit image.
cv::Mat DecodeImage(const cv::Mat& bytes);

/// True if `bytes` begin with a JPEG's start-of-image marker (FF D8 FF).
bool IsJpeg(const cv::Mat& bytes);

}  // namespace teleop::vision
