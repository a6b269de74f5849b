#include "server/app/camera_info.h"

#include <cmath>
#include <stdexcept>
#include <vector>

#include "server/app/pipeline.h"

namespace teleop::server::app {

namespace {

std::vector<double> RowMajor(const cv::Mat& m) {
  cv::Mat d;
  m.convertTo(d, CV_64F);
  return std::vector<double>(d.begin<double>(), d.end<double>());
}

}  // namespace

nlohmann::json CameraInfoMsg(const vision::StereoCalibration& calibration,
                             const std::string& camera, double scale, int64_t epoch_ns) {
  if (camera != "left" && camera != "right")
    throw std::invalid_argument("camera_info: no camera '" + camera + "' (left or right)");
  if (!(scale > 0)) throw std::invalid_argument("camera_info: scale must be > 0");
  const bool left = camera == "left";
  std::vector<double> k = RowMajor(left ? calibration.M1 : calibration.M2);
  std::vector<double> p = RowMajor(left ? calibration.P1 : calibration.P2);
  std::vector<double> d = RowMajor(left ? calibration.D1 : calibration.D2);
  if (k.size() != 9 || p.size() != 12) throw std::invalid_argument("camera_info: bad K or P");
  // Rows 0 and 1 scale (focal length, skew, principal point with the pixel-centre shift, and
  // P's Tx = -fx * baseline); row 2 stays.
  for (std::vector<double>* m : {&k, &p}) {
    const size_t cols = m->size() / 3;
    for (size_t row = 0; row < 2; ++row) {
      for (size_t col = 0; col < cols; ++col) (*m)[row * cols + col] *= scale;
      (*m)[row * cols + 2] += 0.5 * scale - 0.5;
    }
  }
  const bool plumb_bob = d.size() <= 5;
  if (plumb_bob) d.resize(5, 0.0);
  const int width = static_cast<int>(std::lround(calibration.image_size.width * scale));
  const int height = static_cast<int>(std::lround(calibration.image_size.height * scale));
  return {{"header",
           {{"stamp", RosTime(epoch_ns)}, {"frame_id", "camera_" + camera + "_optical_frame"}}},
          {"height", height},
          {"width", width},
          {"distortion_model", plumb_bob ? "plumb_bob" : "rational_polynomial"},
          {"d", d},
          {"k", k},
          {"r", RowMajor(left ? calibration.R1 : calibration.R2)},
          {"p", p},
          {"binning_x", 0},
          {"binning_y", 0},
          {"roi",
           {{"x_offset", 0}, {"y_offset", 0}, {"height", 0}, {"width", 0}, {"do_rectify", false}}}};
}

}  // namespace teleop::server::app
