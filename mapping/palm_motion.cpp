#include "mapping/palm_motion.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace teleop::mapping {

PalmMotionDetector::PalmMotionDetector(const PalmMotionOptions& options) : options_(options) {
  if (!(options.threshold_m > 0.0) || !std::isfinite(options.threshold_m))
    throw std::invalid_argument("palm motion threshold must be positive (m)");
  if (!(options.settle_speed_mps > 0.0) || !std::isfinite(options.settle_speed_mps))
    throw std::invalid_argument("palm settle speed must be positive (m/s)");
  if (options.min_fingers < 1) throw std::invalid_argument("palm motion needs at least 1 finger");
  if (options.settle_ns < 0) throw std::invalid_argument("palm settle time must not be negative");
}

void PalmMotionDetector::Reset(const std::map<std::string, Eigen::Vector3d>& tips) {
  reference_ = tips;
  slow_since_ns_.reset();
}

PalmMotion PalmMotionDetector::Update(int64_t stamp_ns,
                                      const std::map<std::string, Eigen::Vector3d>& tips) {
  PalmMotion out;
  // The mean tip speed since the previous frame, over the tips seen in both.
  double path = 0.0;
  int moved_tips = 0;
  for (const auto& [finger, p] : tips) {
    const auto before = previous_.find(finger);
    if (before == previous_.end()) continue;
    path += (p - before->second).norm();
    ++moved_tips;
  }
  if (previous_ns_ && stamp_ns > *previous_ns_ && moved_tips > 0)
    out.speed_mps = path / moved_tips / (1e-9 * static_cast<double>(stamp_ns - *previous_ns_));
  previous_ = tips;
  previous_ns_ = stamp_ns;
  if (out.speed_mps < options_.settle_speed_mps) {
    if (!slow_since_ns_) slow_since_ns_ = stamp_ns;
  } else {
    slow_since_ns_.reset();
  }
  out.settled = slow_since_ns_ && stamp_ns - *slow_since_ns_ >= options_.settle_ns;

  // Whole-hand translation: every tip's displacement along the tips' mean displacement.
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  std::map<std::string, Eigen::Vector3d> displacement;
  for (const auto& [finger, p] : tips) {
    const auto start = reference_.find(finger);
    if (start == reference_.end()) continue;
    displacement[finger] = p - start->second;
    mean += p - start->second;
  }
  out.fingers = static_cast<int>(displacement.size());
  if (out.fingers < options_.min_fingers || mean.norm() == 0.0) return out;
  const Eigen::Vector3d direction = mean.normalized();
  out.shift_m = std::numeric_limits<double>::infinity();
  for (const auto& [finger, d] : displacement)
    out.shift_m = std::min(out.shift_m, d.dot(direction));
  out.moved = out.shift_m >= options_.threshold_m;
  out.clutch = options_.auto_clutch && out.moved && !out.settled;
  out.reanchor = options_.auto_clutch && out.moved && out.settled;
  if (out.reanchor) Reset(tips);
  return out;
}

}  // namespace teleop::mapping
