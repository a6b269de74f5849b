#pragma once

#include <opencv2/core.hpp>
#include <vector>

namespace teleop::vision {

/// A straight motion smear: the image of a marker moved `length_px` along `direction` (a
/// unit vector, image px; its sign does not matter) while the shutter was open.
struct Smear {
  cv::Point2d direction{1.0, 0.0};
  double length_px = 0.0;
};

/// The share (0..1) of the segment from p - L/2 d to p + L/2 d that lies inside the convex
/// polygon `polygon` (vertices in order, image px): how dark p is after the smear.
double SmearedCover(const std::vector<cv::Point2d>& polygon, const cv::Point2d& p,
                    const Smear& smear);

}  // namespace teleop::vision
