#include "server/bench.h"

namespace teleop::server {

nlohmann::json BenchVision() {
  return {{"stereo_640x480_ms_median", nullptr},  {"stereo_1280x720_ms_median", nullptr},
          {"stereo_1280x720_ms_p99", nullptr},    {"aruco_1280x720_ms_median", nullptr},
          {"speedup_vs_aruco_1280x720", nullptr}};
}

}  // namespace teleop::server
