#include "vision/opencv_threads.h"

#include <gtest/gtest.h>
#include <stdlib.h>

#include <mutex>
#include <opencv2/core/utility.hpp>
#include <set>
#include <thread>

namespace teleop::vision {
namespace {

/// The threads a parallel loop of OpenCV ran on.
size_t ThreadsOfAParallelLoop() {
  std::mutex mutex;
  std::set<std::thread::id> threads;
  cv::parallel_for_(cv::Range(0, 256), [&](const cv::Range& range) {
    volatile double sink = 0;
    for (int i = range.start; i < range.end; ++i)
      for (int k = 0; k < 20000; ++k) sink = sink + k;
    const std::lock_guard<std::mutex> lock(mutex);
    threads.insert(std::this_thread::get_id());
  });
  return threads.size();
}

TEST(OpenCvThreads, OneKeepsEveryParallelLoopOnTheCallingThread) {
  ASSERT_EQ(::setenv("OPENCV_FOR_THREADS_NUM", "1", 1), 0);
  EXPECT_EQ(ApplyOpenCvThreadsFromEnvironment(), 1);
  EXPECT_EQ(cv::getNumThreads(), 1);
  EXPECT_EQ(ThreadsOfAParallelLoop(), 1u);
  ::unsetenv("OPENCV_FOR_THREADS_NUM");
}

TEST(OpenCvThreads, UnsetEmptyOrNotAPositiveIntegerLeavesOpenCvsDefault) {
  const int before = cv::getNumThreads();
  ::unsetenv("OPENCV_FOR_THREADS_NUM");
  EXPECT_EQ(ApplyOpenCvThreadsFromEnvironment(), 0);
  for (const char* value : {"", "0", "-2", "two", "3x", "99999"}) {
    ASSERT_EQ(::setenv("OPENCV_FOR_THREADS_NUM", value, 1), 0);
    EXPECT_EQ(ApplyOpenCvThreadsFromEnvironment(), 0) << "'" << value << "'";
    EXPECT_EQ(cv::getNumThreads(), before) << "'" << value << "'";
  }
  ::unsetenv("OPENCV_FOR_THREADS_NUM");
}

}  // namespace
}  // namespace teleop::vision
