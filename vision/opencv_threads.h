#pragma once

namespace teleop::vision {

/// Applies OpenCV's own `OPENCV_FOR_THREADS_NUM` (a positive integer: how many threads
/// OpenCV's parallel loops may use, 1 = on the calling thread only). Debian's OpenCV runs
/// its loops on TBB, which ignores that variable, so it is applied here with
/// cv::setNumThreads. Unset, empty or not a positive integer: OpenCV's default stays.
/// Returns the number applied, 0 if none.
int ApplyOpenCvThreadsFromEnvironment();

}  // namespace teleop::vision
