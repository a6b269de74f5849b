#include <gtest/gtest.h>

#include "vision/opencv_threads.h"

namespace {

/// The server tests apply OPENCV_FOR_THREADS_NUM as bh4-teleop's main() does: the TSan run
/// sets it to 1, because TSan cannot see TBB's hand-offs between OpenCV's worker threads.
class OpenCvThreadsEnvironment : public ::testing::Environment {
 public:
  void SetUp() override { teleop::vision::ApplyOpenCvThreadsFromEnvironment(); }
};

[[maybe_unused]] ::testing::Environment* const kOpenCvThreads =
    ::testing::AddGlobalTestEnvironment(new OpenCvThreadsEnvironment);

}  // namespace
