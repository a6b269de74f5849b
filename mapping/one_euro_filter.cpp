#include "mapping/one_euro_filter.h"

#include <cmath>
#include <numbers>

namespace teleop::mapping {
namespace {

double Alpha(double cutoff_hz, double dt_s) {
  const double tau = 1.0 / (2.0 * std::numbers::pi * cutoff_hz);
  return 1.0 / (1.0 + tau / dt_s);
}

}  // namespace

Eigen::Vector3d OneEuroFilter3::Filter(const Eigen::Vector3d& position_m, int64_t stamp_ns) {
  if (!options_.enabled) {
    initialized_ = false;
    return position_m;
  }
  if (!initialized_) {
    initialized_ = true;
    last_stamp_ns_ = stamp_ns;
    x_ = position_m;
    dx_.setZero();
    return x_;
  }
  if (stamp_ns <= last_stamp_ns_) return x_;
  const double dt_s = static_cast<double>(stamp_ns - last_stamp_ns_) * 1e-9;
  last_stamp_ns_ = stamp_ns;
  const Eigen::Vector3d raw_speed = (position_m - x_) / dt_s;
  const double a_d = Alpha(options_.d_cutoff_hz, dt_s);
  dx_ = a_d * raw_speed + (1.0 - a_d) * dx_;
  const double cutoff = options_.min_cutoff_hz + options_.beta * dx_.norm();
  const double a = Alpha(cutoff, dt_s);
  x_ = a * position_m + (1.0 - a) * x_;
  return x_;
}

}  // namespace teleop::mapping
