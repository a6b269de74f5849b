#pragma once

#include <cstdint>
#include <opencv2/core.hpp>

namespace teleop::vision {

/// Bilinear grey level of an 8-bit image at (x, y); the caller keeps (x, y) and
/// (x + 1, y + 1) inside the image.
inline float Bilinear(const cv::Mat& grey, float x, float y) {
  const int ix = static_cast<int>(x), iy = static_cast<int>(y);
  const float fx = x - ix, fy = y - iy;
  const uint8_t* r0 = grey.ptr<uint8_t>(iy) + ix;
  const uint8_t* r1 = r0 + grey.step[0];
  const float top = r0[0] + fx * (r0[1] - r0[0]);
  const float bottom = r1[0] + fx * (r1[1] - r1[0]);
  return top + fy * (bottom - top);
}

}  // namespace teleop::vision
