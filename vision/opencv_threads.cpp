#include "vision/opencv_threads.h"

#include <cstdlib>
#include <opencv2/core/utility.hpp>
#include <string>

namespace teleop::vision {

int ApplyOpenCvThreadsFromEnvironment() {
  const char* value = std::getenv("OPENCV_FOR_THREADS_NUM");
  if (value == nullptr || *value == '\0') return 0;
  char* end = nullptr;
  const long threads = std::strtol(value, &end, 10);
  if (*end != '\0' || threads < 1 || threads > 1024) return 0;
  cv::setNumThreads(static_cast<int>(threads));
  return static_cast<int>(threads);
}

}  // namespace teleop::vision
