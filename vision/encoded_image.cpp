#include "vision/encoded_image.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace teleop::vision {

cv::Mat DecodeImage(const cv::Mat& bytes) {
  if (bytes.empty() || bytes.depth() != CV_8U || !bytes.isContinuous()) return {};
  // imdecode reports a damaged image as an empty Mat (its decoders' exceptions stay inside).
  cv::Mat image = cv::imdecode(bytes.reshape(1, 1), cv::IMREAD_UNCHANGED);
  if (image.empty() || image.depth() != CV_8U) return {};
  if (image.channels() == 4) cv::cvtColor(image, image, cv::COLOR_BGRA2BGR);
  if (image.channels() != 1 && image.channels() != 3) return {};
  return image;
}

bool IsJpeg(const cv::Mat& bytes) {
  if (bytes.empty() || bytes.depth() != CV_8U || !bytes.isContinuous() || bytes.total() < 3)
    return false;
  const uchar* b = bytes.ptr<uchar>();
  return b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF;
}

}  // namespace teleop::vision
